#include "dynamics/skin_block.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>

#include "dynamics/first_order_hold.h"
#include "neuro/spinal_neuron.h"

namespace fetalsim::dynamics {

namespace {
std::vector<const contact::SkinMesh*> meshes(const std::vector<SkinPart>& parts) {
  std::vector<const contact::SkinMesh*> m;
  for (const SkinPart& part : parts) m.push_back(&part.mesh);
  return m;
}
std::vector<const contact::SkinMesh*> fluidMeshes(const std::vector<SkinPart>& parts) {
  std::vector<const contact::SkinMesh*> m;
  for (const SkinPart& part : parts) m.push_back(&part.fluidMesh());
  return m;
}
std::vector<std::vector<contact::SkinFace>> probeFaces(const std::vector<SkinPart>& parts) {
  std::vector<std::vector<contact::SkinFace>> f;
  for (const SkinPart& part : parts) f.push_back(contact::probeFaces(part.points));
  return f;
}
}  // namespace

SkinBlock::SkinBlock(SkinParams p)
    : p_(std::move(p)), field_(meshes(p_.parts)), fluid_field_(fluidMeshes(p_.parts)), point_field_(contact::PressureField::ofFaces(probeFaces(p_.parts))) {
  points_ = point_field_.faces();
  faces_ = field_.faces();
  for (const SkinPart& part : p_.parts)
    for (const contact::TactilePoint& pt : part.points)
      if (!(std::abs(pt.normal.norm() - 1.0) < 1e-6))
        throw std::invalid_argument("skin: a tactile point has no unit normal (attach it to its skin's faces)");
  field_params_.wall = p_.wall;
  field_params_.wall_centre = p_.wall_centre;
  field_params_.fluid = p_.fluid;
  setUpMeasures();  // also each face's area, for the force totals
  if (p_.self_contact) {
    std::vector<int> segments;
    std::vector<std::vector<Eigen::Vector3d>> probes;
    std::vector<const contact::SkinMesh*> surfaces;
    for (const SkinPart& part : p_.parts) {
      segments.push_back(static_cast<int>(part.segment));
      surfaces.push_back(part.surface.triangles.empty() ? &part.mesh : &part.surface);
      probes.emplace_back();
      for (const contact::TactilePoint& pt : part.points) probes.back().push_back(pt.position);
    }
    self_ = std::make_unique<contact::SelfContact>(meshes(p_.parts), segments, p_.self_contact_ignore,
                                                   p_.self_contact_grid, p_.self_contact_margin, probes, surfaces);
  }
  for (SkinPart& part : p_.parts) part.surface = contact::SkinMesh{};  // held by the grids now
}

std::vector<std::string> SkinBlock::stateNames() const {
  return betweenSteps() ? std::vector<std::string>{} : sensorStateNames();
}

std::vector<std::string> SkinBlock::stepOutputNames() const {
  return betweenSteps() ? sensorStateNames() : std::vector<std::string>{};
}

std::vector<std::string> SkinBlock::sensorStateNames() const {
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
  ws->p_wall.assign(faces_, 0.0);
  ws->p_fluid.assign(fluid_field_.faces(), 0.0);
  ws->fluid_force.assign(6, 0.0);
  ws->wall_chunk_zero.assign(field_.totalChunks(), 0);
  ws->p_point.assign(points_, 0.0);
  ws->part_force.assign(6 * p_.parts.size(), 0.0);
  ws->p_self.assign(faces_, 0.0);
  ws->self_other.assign(faces_, -1);
  ws->self_other_region.assign(faces_, -1);
  ws->motion.assign(p_.parts.size(), contact::PartMotion{});
  if (self_) ws->self_scratch = self_->makeScratch();
  ws->p_point_wall.assign(points_, 0.0);
  ws->point_force.assign(6, 0.0);
  ws->p_point_self.assign(points_, 0.0);
  if (self_) ws->tactile_scratch = self_->makeScratch();
  if (betweenSteps()) {
    ws->held_states.assign(kStates * points_, 0.0);
    ws->held_drives.assign((2 + static_cast<std::size_t>(p_.sensor_refine)) * points_, 0.0);
    ws->sense_point.assign(points_, 1);
    ws->sense_part.assign(p_.parts.size(), 1);
    ws->held_points.assign((1 + static_cast<std::size_t>(p_.sensor_refine)) * points_, 0);
  }
  return ws;
}

void SkinBlock::initialState(std::mt19937_64&, double* y0) const {
  for (std::size_t i = 0; i < stateSize(); ++i) y0[i] = 0.0;
}

// Stages 4-5: per part on its segment's current motion the wall over the physics faces near it
// and the fluid over the fluid faces, then self-contact between the parts (its forces added to
// the parts'), the force totals, then (sensors in the solver) the points' pressures.
void SkinBlock::sense(const EvalContext& ctx, const double*) const {
  const BodyKinematics& kin = *ctx.kinematics;
  SkinWorkspace& ws = workspaceOf<SkinWorkspace>(ctx);
  double* p_wall = ws.p_wall.data();
  double* part_force = ws.part_force.data();
  double* ff = ws.fluid_force.data();
  // The wall force Σ p_wall·A over the faces outside the wall's sphere (the others add zeros).
  double wall_force = 0, wall_energy = 0;
  for (std::size_t pi = 0; pi < p_.parts.size(); ++pi) {
    const std::size_t s = p_.parts[pi].segment;
    ws.motion[pi] = contact::PartMotion{&kin.R[9 * s], &kin.p[3 * s], &kin.w[3 * s], &kin.v[3 * s]};
    double* f = part_force + 6 * pi;
    field_.calcWall(pi, ws.motion[pi], field_params_, p_wall, f, ws.wall_chunk_zero.data() + field_.firstChunk(pi),
                    &wall_force, &wall_energy);
    fluid_field_.calcFluid(pi, ws.motion[pi], field_params_, ws.p_fluid.data(), ff);
    for (int i = 0; i < 6; ++i) f[i] += ff[i];
  }
  ws.wall_force = wall_force;
  ws.wall_energy = wall_energy;
  if (self_) {
    const contact::SelfContactOutput out{ws.p_self.data(), ws.self_other.data(), ws.self_other_region.data(), part_force};
    // A Jacobian column linearises the self-contact depths about the last ordinary evaluation.
    const contact::SelfContactTotals tot =
        self_->calc(ws.motion.data(), p_.self_contact_params, ws.self_scratch, out, ctx.jacobian_column);
    ws.self_force = tot.force;
    ws.self_energy = tot.energy;
  }
  if (!betweenSteps()) sensePoints(ctx);
}

// Each point as a face of zero area in the probe field (wall and fluid at the point), plus the
// self-contact pressure at the point (zero but where it lies inside another segment's skin).
// Between steps, of the points the workspace's sense mask names only (their parts' wall and
// fluid, their clusters' self-contact; the others' may be left as they were).
void SkinBlock::sensePoints(const EvalContext& ctx) const {
  if (points_ == 0) return;
  const BodyKinematics& kin = *ctx.kinematics;
  SkinWorkspace& ws = workspaceOf<SkinWorkspace>(ctx);
  const unsigned char* mask = ws.sense_all ? nullptr : ws.sense_part.data();
  const unsigned char* point_mask = ws.sense_all ? nullptr : ws.sense_point.data();
  double* pp = ws.p_point.data();
  for (std::size_t pi = 0; pi < p_.parts.size(); ++pi) {
    const std::size_t s = p_.parts[pi].segment;
    ws.motion[pi] = contact::PartMotion{&kin.R[9 * s], &kin.p[3 * s], &kin.w[3 * s], &kin.v[3 * s]};
    if (p_.parts[pi].points.empty() || (mask && !mask[pi])) continue;
    point_field_.calcPart(pi, ws.motion[pi], field_params_, pp, ws.p_point_wall.data(), ws.point_force.data());
  }
  if (self_) {
    double* ps = ws.p_point_self.data();
    self_->calcProbes(ws.motion.data(), p_.self_contact_params, ws.tactile_scratch, ps, mask, point_mask);
    for (std::size_t k = 0; k < points_; ++k)
      if (ps[k] > 0) pp[k] += ps[k];
  }
}

void SkinBlock::senseStepState(const EvalContext& ctx, const double*) const { sensePoints(ctx); }

std::vector<std::string> SkinBlock::signalNames() const {
  std::vector<std::string> n;
  for (std::size_t k = 0; k < points_; ++k) n.push_back("merkel" + std::to_string(k));
  for (std::size_t k = 0; k < points_; ++k) n.push_back("in" + std::to_string(k));
  return n;
}

void SkinBlock::signals(const EvalContext& ctx, const double* y, const double* ydot, double* values,
                        double* slopes) const {
  if (betweenSteps()) {
    // The states of the last accepted step; their slopes from the filters' equations (exact:
    // the drive is that step's).
    if (!ctx.step_state) throw std::logic_error("skin: sensors between steps need the run's discrete data");
    const double* cur = ctx.step_state + 2 + kHeld * points_;
    const double tau = p_.merkel.tau(), w = neuro::SpinalFilter::w;
    for (std::size_t k = 0; k < points_; ++k) {
      const double* zk = cur + kHeld * k;
      const double x = zk[0], u = neuro::clip01(x);
      const double raw = neuro::spinalNeuronRaw(u, zk + 1);
      values[k] = x;
      values[points_ + k] = neuro::clip01(raw);
      if (slopes) {
        const double x_dot = (zk[3] - x) / tau;
        const double u_dot = (x > 0 && x < 1) ? x_dot : 0.0;
        const double raw_dot = neuro::SpinalFilter::c1 * w * zk[2] +
                               neuro::SpinalFilter::c2 * (w * (u - zk[1]) - 2.0 * w * zk[2]) +
                               neuro::SpinalFilter::d * u_dot;
        slopes[k] = x_dot;
        slopes[points_ + k] = (raw > 0 && raw < 1) ? raw_dot : 0.0;
      }
    }
    return;
  }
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
  if (betweenSteps()) return;  // no states in y
  const double* p_point = workspaceOf<SkinWorkspace>(ctx).p_point.data();
  for (std::size_t k = 0; k < points_; ++k) {
    const double* yk = y + kStates * k;
    double* dk = ydot + kStates * k;
    dk[0] = contact::merkelDot(p_.merkel, contact::merkelDrive(p_.merkel, p_point[k]), yk[0]);
    neuro::spinalNeuronDot(neuro::clip01(yk[0]), yk + 1, dk + 1);
  }
}

double SkinBlock::potentialEnergy(const EvalContext& ctx, const double* y) const {
  // The wall's ½·E·δ²·A and the self-contact's ¼·E·A·δ² over the physics faces, at the depths
  // and areas the forces are computed from (their sum is the potential of the forces' elastic
  // parts).
  sense(ctx, y);
  const SkinWorkspace& ws = workspaceOf<SkinWorkspace>(ctx);
  return ws.wall_energy + (self_ ? ws.self_energy : 0.0);
}

void SkinBlock::forces(const EvalContext& ctx, const double*, ForceBuffer& out) const {
  const double* part_force = workspaceOf<SkinWorkspace>(ctx).part_force.data();
  for (std::size_t pi = 0; pi < p_.parts.size(); ++pi) {
    double* b = &out.body[6 * p_.parts[pi].segment];
    for (int i = 0; i < 6; ++i) b[i] += part_force[6 * pi + i];
  }
}

// --- between steps: the Merkel → IN cascade advanced exactly ---------------------------------
// Per point z = (x, w1, w2): τ·ẋ = s − x (MODEL.md §3.2) and the spinal-neuron filter driven by
// x (§3.3, §5.1; its input clip is inactive: x stays in [0, 1] since s does), so ż = A·z + B·s.
// With s linear over a piece of length h the solution is z(h) = Φ·z(0) + Γ0·s(0) + Γ1·(s(h) −
// s(0)), the same Φ, Γ for every point (dynamics/first_order_hold.h).
//
// The drive is linear only approximately: it bends at contact onsets (s' jumps where the
// pressure starts) and saturates. So each step [t0, t1] is cut into pieces by halving, per
// point: the drive is sensed at a piece's midpoint, and the points whose drive there is
// farther than sensor_tol from the mean of its ends have both halves halved again, down to
// pieces of h/2^sensor_refine; the other points' two halves are held linear, and deeper
// midpoints sense the refined points alone (their parts' wall and fluid, their clusters'
// self-contact; the kinematics are the whole body's), the others' drives taken linear there.
// (sensor_refine = 0: one piece per step, no midpoint.) The pieces depend on the drives only,
// never on the solver's steps inside the physics, so the physics stays independent of the
// sensors.
namespace {
void cascade(const contact::MerkelParams& m, Eigen::Matrix3d& A, Eigen::Vector3d& B) {
  const double a = 1.0 / m.tau(), w = neuro::SpinalFilter::w;
  A << -a, 0, 0,
       0, 0, w,
       w, -w, -2.0 * w;
  B << a, 0, 0;
}

// The hold over pieces of length h, recomputed only when h changes.
struct HoldCache {
  Eigen::Matrix3d A;
  Eigen::Vector3d B;
  double h = -1;
  FirstOrderHold<3> f;
  const FirstOrderHold<3>& at(double h_new) {
    if (h_new != h) {
      f = firstOrderHold<3>(A, B, h_new);
      h = h_new;
    }
    return f;
  }
};

// One piece for every point: z (3 per point) from drives s0 to s1.
void holdPiece(const FirstOrderHold<3>& f, std::size_t n, const double* s0, const double* s1, double* z) {
  for (std::size_t k = 0; k < n; ++k) {
    double* zk = z + 3 * k;
    const double a = zk[0], b = zk[1], c = zk[2], ds = s1[k] - s0[k];
    for (int i = 0; i < 3; ++i) zk[i] = f.Phi(i, 0) * a + f.Phi(i, 1) * b + f.Phi(i, 2) * c + f.G0[i] * s0[k] + f.G1[i] * ds;
  }
}
}  // namespace

void SkinBlock::initialStepState(double* z) const { std::fill(z, z + stepStateSize(), 0.0); }

void SkinBlock::drives(const EvalContext& ctx, double* s, const unsigned char* points) const {
  const double* p_point = workspaceOf<SkinWorkspace>(ctx).p_point.data();
  for (std::size_t k = 0; k < points_; ++k)
    if (!points || points[k]) s[k] = contact::merkelDrive(p_.merkel, p_point[k]);
}

void SkinBlock::holdStep(StepSense& sense, const double* from, double t0, double t1, double* to,
                         std::size_t stride) const {
  const std::size_t n = points_;
  SkinWorkspace& ws = workspaceOf<SkinWorkspace>(sense.at(t1));
  // Level buffers: the drives at t0, at t1, then one midpoint per halving level.
  double* s0 = ws.held_drives.data();
  double* s1 = s0 + n;
  double* z = ws.held_states.data();
  drives(sense.at(t1), s1);
  for (std::size_t k = 0; k < n; ++k) {
    for (std::size_t i = 0; i < kStates; ++i) z[kStates * k + i] = from[kHeld * k + i];
    s0[k] = from[kHeld * k + 3];
  }
  if (t1 > t0) {
    HoldCache hold;
    cascade(p_.merkel, hold.A, hold.B);
    if (p_.sensor_refine == 0) {
      holdPiece(hold.at(t1 - t0), n, s0, s1, z);
    } else {
      // Depth-first over the pieces, left to right: [a, b] with drives sa, sb at level L, where
      // the points with active[k] set are refined; the others' drives are linear over [a, b]
      // (their midpoint drive the mean of the ends: held as one piece, in exact arithmetic).
      const std::size_t np = p_.parts.size();
      const auto piece = [&](const auto& self, double a, double b, const double* sa, const double* sb, int level,
                             const unsigned char* active) -> void {
        const double m = 0.5 * (a + b);
        double* sm = s1 + n * static_cast<std::size_t>(level + 1);
        unsigned char* failed = ws.held_points.data() + n * static_cast<std::size_t>(level + 1);
        ws.sense_all = level == 0;
        if (level > 0) {
          std::copy(active, active + n, ws.sense_point.begin());
          for (std::size_t pi = 0; pi < np; ++pi) {
            const std::size_t k0 = point_field_.firstFace(pi), k1 = k0 + p_.parts[pi].points.size();
            ws.sense_part[pi] = std::any_of(active + k0, active + k1, [](unsigned char f) { return f != 0; });
          }
        }
        drives(sense.at(m), sm, level == 0 ? nullptr : active);
        bool refine = false;
        for (std::size_t k = 0; k < n; ++k) {
          const double mean = 0.5 * (sa[k] + sb[k]);
          if (!active[k]) {
            sm[k] = mean;
            failed[k] = 0;
            continue;
          }
          failed[k] = std::abs(sm[k] - mean) > p_.sensor_tol;
          refine = refine || failed[k];
        }
        if (!refine || level + 1 >= p_.sensor_refine) {
          holdPiece(hold.at(m - a), n, sa, sm, z);
          holdPiece(hold.at(b - m), n, sm, sb, z);
        } else {
          self(self, a, m, sa, sm, level + 1, failed);
          self(self, m, b, sm, sb, level + 1, failed);
        }
      };
      struct SenseAll {  // every later sense reads every point, however this one ends
        bool& all;
        ~SenseAll() { all = true; }
      } reset{ws.sense_all};
      std::fill(ws.held_points.begin(), ws.held_points.begin() + static_cast<std::ptrdiff_t>(n), 1);
      piece(piece, t0, t1, s0, s1, 0, ws.held_points.data());
    }
  }
  if (!to) return;  // the states stay in ws.held_states
  for (std::size_t k = 0; k < n; ++k) {
    for (std::size_t i = 0; i < kStates; ++i) to[stride * k + i] = z[kStates * k + i];
    if (stride == kHeld) to[stride * k + 3] = s1[k];
  }
}

// After an accepted step to t: the last step's end becomes the start, and the states at t
// follow from the drives sensed over the step.
void SkinBlock::advanceStepState(StepSense& sense, double t, double* z) const {
  if (t < z[1]) throw std::logic_error("skin: between-step states advanced backwards in time");
  const std::size_t n = kHeld * points_;
  double* prev = z + 2;
  double* cur = prev + n;
  std::copy(cur, cur + n, prev);
  z[0] = z[1];
  holdStep(sense, prev, z[0], t, cur, kHeld);
  z[1] = t;
}

// A sample at t in [t_prev, t_cur]: the same construction from t_prev to t; at t = t_cur it is
// the state advanced to, bit for bit.
void SkinBlock::sampleStepState(StepSense& sense, double t, const double* z, double* row) const {
  holdStep(sense, z + 2, z[0], std::max(t, z[0]), row, kStates);
}

}  // namespace fetalsim::dynamics
