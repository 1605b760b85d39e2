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
  setUpMeasures();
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
  return ws;
}

void SkinBlock::initialState(std::mt19937_64&, double* y0) const {
  for (std::size_t i = 0; i < stateSize(); ++i) y0[i] = 0.0;
}

// Stages 4-5: the pressure field of every part on its segment's current motion, then the
// tactile samples.
void SkinBlock::sense(const EvalContext& ctx, const double*) const {
  const BodyKinematics& kin = *ctx.kinematics;
  SkinWorkspace& ws = workspaceOf<SkinWorkspace>(ctx);
  double* p_face = ws.p_face.data();
  double* p_wall = ws.p_wall.data();
  double* part_force = ws.part_force.data();
  for (std::size_t pi = 0; pi < p_.parts.size(); ++pi) {
    const std::size_t s = p_.parts[pi].segment;
    const contact::PartMotion m{&kin.R[9 * s], &kin.p[3 * s], &kin.w[3 * s], &kin.v[3 * s]};
    field_.calcPart(pi, m, field_params_, p_face, p_wall, part_force + 6 * pi);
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

void SkinBlock::forces(const EvalContext& ctx, const double*, ForceBuffer& out) const {
  const double* part_force = workspaceOf<SkinWorkspace>(ctx).part_force.data();
  for (std::size_t pi = 0; pi < p_.parts.size(); ++pi) {
    double* b = &out.body[6 * p_.parts[pi].segment];
    for (int i = 0; i < 6; ++i) b[i] += part_force[6 * pi + i];
  }
}

}  // namespace fetalsim::dynamics
