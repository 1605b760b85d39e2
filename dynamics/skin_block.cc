#include "dynamics/skin_block.h"

#include <limits>

#include "neuro/spinal_neuron.h"

namespace fetalsim::dynamics {

namespace {
std::vector<const contact::SkinMesh*> meshes(const std::vector<SkinPart>& parts) {
  std::vector<const contact::SkinMesh*> m;
  for (const SkinPart& part : parts) m.push_back(&part.mesh);
  return m;
}
std::vector<contact::SampledPart> sampled(const std::vector<SkinPart>& parts) {
  std::vector<contact::SampledPart> s;
  for (const SkinPart& part : parts) s.push_back({&part.mesh, &part.points});
  return s;
}
}  // namespace

SkinBlock::SkinBlock(SkinParams p)
    : p_(std::move(p)), field_(meshes(p_.parts)), sampling_(sampled(p_.parts)) {
  points_ = sampling_.points();
  faces_ = field_.faces();
  field_params_.wall = p_.wall;
  field_params_.wall_centre = p_.wall_centre;
  field_params_.fluid = p_.fluid;
  for (const SkinPart& part : p_.parts)
    for (const auto& f : part.mesh.faces) face_area_.push_back(f.area);
  if (p_.self_contact) {
    std::vector<int> segments;
    for (const SkinPart& part : p_.parts) segments.push_back(static_cast<int>(part.segment));
    self_ = std::make_unique<contact::SelfContact>(meshes(p_.parts), segments, p_.self_contact_ignore,
                                                   p_.self_contact_grid, p_.self_contact_margin);
  }
}

std::vector<std::string> SkinBlock::stateNames() const {
  std::vector<std::string> n;
  for (std::size_t k = 0; k < points_; ++k) {
    const std::string i = std::to_string(k);
    n.push_back("merkel" + i);
    n.push_back("in" + i + "_w1");
    n.push_back("in" + i + "_w2");
  }
  return n;
}

std::unique_ptr<BlockWorkspace> SkinBlock::makeWorkspace() const {
  auto ws = std::make_unique<SkinWorkspace>();
  ws->p_face.assign(faces_, 0.0);
  ws->p_wall.assign(faces_, 0.0);
  ws->p_point.assign(points_, 0.0);
  ws->part_force.assign(6 * p_.parts.size(), 0.0);
  ws->p_self.assign(faces_, 0.0);
  ws->self_other.assign(faces_, -1);
  ws->self_other_region.assign(faces_, -1);
  ws->motion.assign(p_.parts.size(), contact::PartMotion{});
  if (self_) ws->self_scratch = self_->makeScratch();
  return ws;
}

void SkinBlock::initialState(std::mt19937_64&, double* y0) const {
  for (std::size_t i = 0; i < stateSize(); ++i) y0[i] = 0.0;
}

// Stages 4-5: the pressure field of every part on its segment's current motion (wall and
// fluid, then self-contact between the parts, added to the faces' pressures and the parts'
// forces), the force totals, then the tactile samples.
void SkinBlock::sense(const EvalContext& ctx, const double*) const {
  const BodyKinematics& kin = *ctx.kinematics;
  SkinWorkspace& ws = workspaceOf<SkinWorkspace>(ctx);
  double* p_face = ws.p_face.data();
  double* p_wall = ws.p_wall.data();
  double* part_force = ws.part_force.data();
  for (std::size_t pi = 0; pi < p_.parts.size(); ++pi) {
    const std::size_t s = p_.parts[pi].segment;
    ws.motion[pi] = contact::PartMotion{&kin.R[9 * s], &kin.p[3 * s], &kin.w[3 * s], &kin.v[3 * s]};
    field_.calcPart(pi, ws.motion[pi], field_params_, p_face, p_wall, part_force + 6 * pi);
  }
  double wall_force = 0;
  for (std::size_t f = 0; f < faces_; ++f) wall_force += p_wall[f] * face_area_[f];
  ws.wall_force = wall_force;
  if (self_) {
    const contact::SelfContactOutput out{ws.p_self.data(), ws.self_other.data(), ws.self_other_region.data(), part_force};
    const contact::SelfContactTotals tot = self_->calc(ws.motion.data(), p_.self_contact_params, ws.self_scratch, out);
    for (std::size_t f = 0; f < faces_; ++f) p_face[f] += ws.p_self[f];
    ws.self_force = tot.force;
    ws.self_energy = tot.energy;
  }
  sampling_.sample(p_face, ws.p_point.data());
}

std::vector<std::string> SkinBlock::signalNames() const {
  std::vector<std::string> n;
  for (std::size_t k = 0; k < points_; ++k) n.push_back("merkel" + std::to_string(k));
  for (std::size_t k = 0; k < points_; ++k) n.push_back("in" + std::to_string(k));
  return n;
}

void SkinBlock::signals(const EvalContext& ctx, const double* y, const double* ydot, double* values,
                        double* slopes) const {
  for (std::size_t k = 0; k < points_; ++k) {
    const double* yk = y + kStates * k;
    values[k] = yk[0];
    values[points_ + k] = neuro::spinalNeuronOutput(neuro::clip01(yk[0]), yk + 1);  // Merkel → IN, gain 1
    if (slopes) {
      slopes[k] = ydot ? ydot[kStates * k] : 0.0;
      slopes[points_ + k] = std::numeric_limits<double>::quiet_NaN();
    }
  }
}

void SkinBlock::derivatives(const EvalContext& ctx, const double* y, double* ydot) const {
  const double* p_point = workspaceOf<SkinWorkspace>(ctx).p_point.data();
  for (std::size_t k = 0; k < points_; ++k) {
    const double* yk = y + kStates * k;
    double* dk = ydot + kStates * k;
    dk[0] = contact::merkelDot(p_.merkel, contact::merkelDrive(p_.merkel, p_point[k]), yk[0]);
    neuro::spinalNeuronDot(neuro::clip01(yk[0]), yk + 1, dk + 1);
  }
}

double SkinBlock::potentialEnergy(const EvalContext& ctx, const double* y) const {
  sense(ctx, y);
  const SkinWorkspace& ws = workspaceOf<SkinWorkspace>(ctx);
  // The wall: ½·E·δ²·A per face outside the sphere (δ = r − R at the centroid).
  const BodyKinematics& kin = *ctx.kinematics;
  double wall = 0;
  for (const SkinPart& part : p_.parts) {
    const auto R = kin.R_WB(part.segment);
    const auto o = kin.p_WB(part.segment);
    for (const auto& f : part.mesh.faces) {
      const double delta = (o + R * f.centroid - p_.wall_centre).norm() - p_.wall.radius;
      if (delta > 0) wall += 0.5 * p_.wall.stiffness * delta * delta * f.area;
    }
  }
  return wall + (self_ ? ws.self_energy : 0.0);
}

void SkinBlock::forces(const EvalContext& ctx, const double*, ForceBuffer& out) const {
  const double* part_force = workspaceOf<SkinWorkspace>(ctx).part_force.data();
  for (std::size_t pi = 0; pi < p_.parts.size(); ++pi) {
    double* b = &out.body[6 * p_.parts[pi].segment];
    for (int i = 0; i < 6; ++i) b[i] += part_force[6 * pi + i];
  }
}

}  // namespace fetalsim::dynamics
