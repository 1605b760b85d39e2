#include "dynamics/muscle_bank_block.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>

namespace fetalsim::dynamics {

namespace {
// State layout of one muscle: rate, activation, then (spindles in the solver) the intrafusal
// length and the Ia filter, then the Ib filter (at ib_: 6, or 2 with the spindles between steps).
enum : std::size_t { kRate = 0, kAct = 1, kIntrafusal = 2, kIa = 3 };
// Between-step layout: t_prev, t_cur, then 4 values per muscle at t_prev, then at t_cur.
constexpr std::size_t kSpindle = 4;

struct MuscleWorkspace final : BlockWorkspace {
  std::vector<double> x_a, i_a, x_b, i_b, s, s_new;
  // The extrafusal lengths x = 0.05·l and their rates: as the last senseStepState() found them,
  // and at the two ends of the span that advanceSpindles() interpolates.
  std::vector<double> x_sensed, xdot_sensed, x0, xdot0, x1, xdot1;
  std::vector<double> err;        // advanceSpindles: per muscle, its last step's error over spindle_tol
  std::vector<std::size_t> rest;  // advanceSpindles: the muscles still stepped
};
// Scratch layout of one muscle: normalised length, normalised velocity, tension, F/Fmax.
enum : std::size_t { sLen = 0, sVel = 1, sForce = 2, sForceNorm = 3 };

// A path point on its segment in ground, p = R·r + o, with d = R·r (segment < 0: the point
// itself, d unused).
inline void placePoint(const PathPoint& pp, const BodyKinematics& kin, double* d, double* p) {
  const double* r = pp.point.data();
  if (pp.segment < 0) {
    for (int i = 0; i < 3; ++i) p[i] = r[i];
    return;
  }
  const auto s = static_cast<std::size_t>(pp.segment);
  const double* R = &kin.R[9 * s];
  const double* o = &kin.p[3 * s];
  for (int i = 0; i < 3; ++i) {
    d[i] = R[3 * i] * r[0] + R[3 * i + 1] * r[1] + R[3 * i + 2] * r[2];
    p[i] = d[i] + o[i];
  }
}
Eigen::Vector3d pointW(const PathPoint& pp, const BodyKinematics& kin) {
  double d[3], p[3];
  placePoint(pp, kin, d, p);
  return Eigen::Vector3d(p[0], p[1], p[2]);
}
Eigen::Vector3d velocityW(const PathPoint& pp, const BodyKinematics& kin, const Eigen::Vector3d& p_W) {
  if (pp.segment < 0) return Eigen::Vector3d::Zero();
  return kin.pointVelocity(static_cast<std::size_t>(pp.segment), p_W);
}
// A path point in ground and its velocity there (ground points: fixed): p = R·r + o and
// v = v_o + ω × R·r (BodyKinematics::pointVelocity's, without forming p − o).
inline void pointAndVelocity(const PathPoint& pp, const BodyKinematics& kin, double* p, double* v) {
  double d[3];
  placePoint(pp, kin, d, p);
  if (pp.segment < 0) {
    for (int i = 0; i < 3; ++i) v[i] = 0.0;
    return;
  }
  const auto s = static_cast<std::size_t>(pp.segment);
  const double* w = &kin.w[3 * s];
  const double* vo = &kin.v[3 * s];
  v[0] = vo[0] + (w[1] * d[2] - w[2] * d[1]);
  v[1] = vo[1] + (w[2] * d[0] - w[0] * d[2]);
  v[2] = vo[2] + (w[0] * d[1] - w[1] * d[0]);
}
}  // namespace

void pathLengthAndRate(const std::vector<PathPoint>& path, const BodyKinematics& kin, double* length,
                       double* rate) {
  double L = 0, Ld = 0;
  double p0[3], v0[3], p1[3], v1[3];
  pointAndVelocity(path[0], kin, p0, v0);
  for (std::size_t k = 1; k < path.size(); ++k) {
    pointAndVelocity(path[k], kin, p1, v1);
    const double d0 = p1[0] - p0[0], d1 = p1[1] - p0[1], d2 = p1[2] - p0[2];
    const double n = std::sqrt(d0 * d0 + d1 * d1 + d2 * d2);
    L += n;
    if (n > 0) Ld += (d0 * (v1[0] - v0[0]) + d1 * (v1[1] - v0[1]) + d2 * (v1[2] - v0[2])) / n;
    for (int i = 0; i < 3; ++i) p0[i] = p1[i], v0[i] = v1[i];
  }
  *length = L;
  if (rate) *rate = Ld;
}

namespace {
// One straight piece of a muscle, a to b in ground, possibly wrapped over a surface of
// segment w with tangent points t1, t2 (ground).
struct Piece {
  Eigen::Vector3d a, b, t1, t2;
  double length = 0;
  int w = -1;  // the wrapping surface's segment; -1: straight (or wrapped over a ground surface)
  bool wrapped = false;
};

Piece piece(const MuscleSpec& m, std::size_t k, const BodyKinematics& kin) {
  Piece p;
  p.a = pointW(m.path[k], kin);
  p.b = pointW(m.path[k + 1], kin);
  p.length = (p.b - p.a).norm();
  for (const PathWrap& w : m.wraps) {
    Eigen::Isometry3d X_GS = w.X_BS;
    if (w.segment >= 0) {
      const auto s = static_cast<std::size_t>(w.segment);
      Eigen::Isometry3d X_GB = Eigen::Isometry3d::Identity();
      X_GB.linear() = kin.R_WB(s);
      X_GB.translation() = kin.p_WB(s);
      X_GS = X_GB * w.X_BS;
    }
    const muscles::WrapResult r = muscles::wrapPiece(w.shape, w.radius, X_GS.inverse() * p.a, X_GS.inverse() * p.b);
    if (!r.wrapped) continue;
    p.wrapped = true;
    p.w = w.segment;
    p.t1 = X_GS * r.t1;
    p.t2 = X_GS * r.t2;
    p.length = r.length;
    break;
  }
  return p;
}
}  // namespace

// With a wrap, by the envelope property: dL/dt = u1·(v_a − v_W(a)) + u2·(v_b − v_W(b)), u1 the
// unit vector from t1 to a, u2 from t2 to b, v_W(x) the velocity of the surface's segment at x.
void pathLengthAndRate(const MuscleSpec& m, const BodyKinematics& kin, double* length, double* rate) {
  if (m.wraps.empty()) {
    pathLengthAndRate(m.path, kin, length, rate);
    return;
  }
  double L = 0, Ld = 0;
  for (std::size_t k = 0; k + 1 < m.path.size(); ++k) {
    const Piece p = piece(m, k, kin);
    L += p.length;
    if (!rate) continue;
    const Eigen::Vector3d va = velocityW(m.path[k], kin, p.a), vb = velocityW(m.path[k + 1], kin, p.b);
    if (!p.wrapped) {
      if (p.length > 0) Ld += (p.b - p.a).dot(vb - va) / p.length;
      continue;
    }
    const Eigen::Vector3d wa = p.w >= 0 ? kin.pointVelocity(static_cast<std::size_t>(p.w), p.a) : Eigen::Vector3d::Zero();
    const Eigen::Vector3d wb = p.w >= 0 ? kin.pointVelocity(static_cast<std::size_t>(p.w), p.b) : Eigen::Vector3d::Zero();
    Ld += (p.a - p.t1).normalized().dot(va - wa) + (p.b - p.t2).normalized().dot(vb - wb);
  }
  *length = L;
  if (rate) *rate = Ld;
}

std::vector<Eigen::Vector3d> pathPolyline(const MuscleSpec& m, const BodyKinematics& kin) {
  std::vector<Eigen::Vector3d> out;
  for (std::size_t k = 0; k + 1 < m.path.size(); ++k) {
    const Piece p = piece(m, k, kin);
    if (k == 0) out.push_back(p.a);
    if (p.wrapped) {
      out.push_back(p.t1);
      out.push_back(p.t2);
    }
    out.push_back(p.b);
  }
  return out;
}

MuscleBankBlock::MuscleBankBlock(MuscleBankParams p) : p_(std::move(p)) {
  if (p_.spindles_between_steps) {
    ns_ = 5;
    ib_ = 2;
    if (!(p_.spindle_tol > 0)) throw std::invalid_argument("muscles: the spindles' tolerance must be positive");
  }
  for (const auto& m : p_.muscles) {
    if (m.path.size() < 2) throw std::invalid_argument("muscle '" + m.name + "': a path needs two points");
    if (!(m.params.l0 > 0) || !(m.params.f_max > 0))
      throw std::invalid_argument("muscle '" + m.name + "': natural length and Fmax must be positive");
  }
}

std::vector<std::string> MuscleBankBlock::stateNames() const {
  static const char* s[] = {"rate", "activation", "intrafusal", "ia_f1", "ia_f2", "ia_f3", "ib_f1", "ib_f2", "ib_f3"};
  static const char* b[] = {"rate", "activation", "ib_f1", "ib_f2", "ib_f3"};
  std::vector<std::string> n;
  for (const auto& m : p_.muscles)
    for (std::size_t k = 0; k < ns_; ++k) n.push_back(m.name + "." + (ns_ == kStates ? s[k] : b[k]));
  return n;
}

// Typical magnitudes (docs/integrators.md, measured over 5 s of simple_uneven: 99th
// percentiles rate 147 /s, activation 0.95, intrafusal 0.054, Ia filters 0.003, Ib 0.4-1.6).
void MuscleBankBlock::stateScales(double* scale) const {
  static const double s[kStates] = {100.0, 1.0, 0.05, 3e-3, 3e-3, 3e-3, 1.0, 1.0, 1.0};
  static const double b[5] = {100.0, 1.0, 1.0, 1.0, 1.0};
  for (std::size_t j = 0; j < p_.muscles.size(); ++j)
    for (std::size_t k = 0; k < ns_; ++k) scale[ns_ * j + k] = ns_ == kStates ? s[k] : b[k];
}

void MuscleBankBlock::restingSpindle(std::size_t j, double* s) const {
  const MuscleSpec& m = p_.muscles[j];
  const double x = 0.05 * m.l_init, z = muscles::spindleRestingZ(x, fusimotor(m.rest_alpha, m.rest_gamma));
  s[0] = x - z;
  s[1] = s[2] = s[3] = z;
}

void MuscleBankBlock::initialState(std::mt19937_64&, double* y0) const {
  // At rest in the initial posture (l = l_init, 1 by the definition of L0 unless the natural
  // length is the slack length): the motor rate and activation for the α rate held before
  // t = 0, the spindle and both filters at their steady states for that drive and length.
  for (std::size_t j = 0; j < p_.muscles.size(); ++j) {
    const MuscleSpec& m = p_.muscles[j];
    double* y = y0 + ns_ * j;
    const double q = 150.0 * m.rest_alpha, a = std::min(muscles::activationDrive(q), 1.0);
    const double fbar = muscles::muscleForce(m.params, a, m.l_init, 0.0) / m.params.f_max;
    y[kRate] = q;
    y[kAct] = a;
    if (ns_ == kStates) restingSpindle(j, y + kIntrafusal);
    for (std::size_t k = 0; k < 3; ++k) y[ib_ + k] = fbar;
  }
}

void MuscleBankBlock::sense(const EvalContext& ctx, const double* y) const {
  for (std::size_t j = 0; j < p_.muscles.size(); ++j) {
    const MuscleSpec& m = p_.muscles[j];
    double L, Ld;
    pathLengthAndRate(m, *ctx.kinematics, &L, &Ld);
    double* s = ctx.scratch + 4 * j;
    s[sLen] = L / m.params.l0;
    s[sVel] = muscles::normalisedVelocity(m.params, Ld);
    const double a = std::clamp(y[ns_ * j + kAct], 0.0, 1.0);
    s[sForce] = muscles::muscleForce(m.params, a, s[sLen], s[sVel]);
    s[sForceNorm] = s[sForce] / m.params.f_max;
  }
}

std::vector<std::string> MuscleBankBlock::signalNames() const {
  std::vector<std::string> n;
  for (std::size_t j = 0; j < p_.muscles.size(); ++j) n.push_back("ia" + std::to_string(j));
  for (std::size_t j = 0; j < p_.muscles.size(); ++j) n.push_back("ib" + std::to_string(j));
  return n;
}

void MuscleBankBlock::signals(const EvalContext& ctx, const double* y, const double* ydot, double* values,
                              double* slopes) const {
  const std::size_t n = p_.muscles.size();
  const double* spindles = ns_ == kStates ? nullptr : ctx.step_state + 2 + kSpindle * n;  // at t_cur
  for (std::size_t j = 0; j < n; ++j) {
    const double* yj = y + ns_ * j;
    double xd[3];
    const double ib = muscles::tendonOrganDot(p_.tendon, ctx.scratch[4 * j + sForceNorm], yj + ib_, xd);
    values[n + j] = muscles::tendonOrganNormalised(p_.tendon, ib);
    if (slopes) slopes[n + j] = std::numeric_limits<double>::quiet_NaN();  // biproper: estimated
    if (!spindles) {
      values[j] = muscles::iaRate(p_.spindle, yj + kIa) / 150.0;
      if (slopes) slopes[j] = ydot ? p_.spindle.gain * ydot[ns_ * j + kIa + 2] / 150.0 : 0.0;
      continue;
    }
    // Between steps: the advanced state (during a step, the state at its start), and the exact
    // slope of Ia at it for the extrafusal length sensed now.
    const double* sj = spindles + kSpindle * j;
    values[j] = muscles::iaRate(p_.spindle, sj + 1) / 150.0;
    if (slopes) {
      double fd[3];
      muscles::iaFilterDot(p_.spindle, 0.05 * ctx.scratch[4 * j + sLen] - sj[0], sj + 1, fd);
      slopes[j] = p_.spindle.gain * fd[2] / 150.0;
    }
  }
}

std::vector<DelayedRead> MuscleBankBlock::delayedReads() const {
  std::vector<DelayedRead> r;
  for (std::size_t j = 0; j < p_.muscles.size(); ++j) {
    r.push_back({p_.alpha_signal + std::to_string(j), p_.efferent_delay});
    r.push_back({p_.gamma_signal + std::to_string(j), p_.efferent_delay});
  }
  return r;
}

void MuscleBankBlock::derivatives(const EvalContext& ctx, const double* y, double* ydot) const {
  for (std::size_t j = 0; j < p_.muscles.size(); ++j) {
    const double* yj = y + ns_ * j;
    double* dj = ydot + ns_ * j;
    const double alpha = ctx.delayed[2 * j], gamma = ctx.delayed[2 * j + 1];
    const double* s = ctx.scratch + 4 * j;
    // Activation (§4.1): m = 150·y_α(t − 10 ms).
    dj[kRate] = muscles::activationRateDot(150.0 * alpha, yj[kRate]);
    const double a = yj[kAct];
    dj[kAct] = muscles::activationDot(muscles::activationDrive(yj[kRate]), a);
    if (a >= 1.0 && dj[kAct] > 0) dj[kAct] = 0;  // a <= 1
    // Spindle (§4.3): fusimotor drive i = 150·(0.5·y_α + 1.0·y_γ), both 10 ms late.
    if (ns_ == kStates) {
      const double x = 0.05 * s[sLen];
      dj[kIntrafusal] = muscles::intrafusalVelocity(p_.spindle, x, yj[kIntrafusal], fusimotor(alpha, gamma));
      muscles::iaFilterDot(p_.spindle, x - yj[kIntrafusal], yj + kIa, dj + kIa);
    }
    // Tendon organ (§4.4).
    muscles::tendonOrganDot(p_.tendon, s[sForceNorm], yj + ib_, dj + ib_);
  }
}

void MuscleBankBlock::forces(const EvalContext& ctx, const double*, ForceBuffer& out) const {
  const BodyKinematics& kin = *ctx.kinematics;
  for (std::size_t j = 0; j < p_.muscles.size(); ++j) {
    const double F = ctx.scratch[4 * j + sForce];
    if (F <= 0) continue;
    const MuscleSpec& m = p_.muscles[j];
    const auto& path = m.path;
    // Each straight piece pulls its two end points towards each other with the tension; a
    // wrapped piece pulls its ends towards the tangent points, and the surface's segment
    // towards the ends at the tangent points (a frictionless surface).
    for (std::size_t k = 0; k + 1 < path.size(); ++k) {
      const Piece p = piece(m, k, kin);
      const Eigen::Vector3d ta = p.wrapped ? p.t1 : p.b, tb = p.wrapped ? p.t2 : p.a;
      const Eigen::Vector3d fa = F * (ta - p.a).normalized(), fb = F * (tb - p.b).normalized();
      if (path[k].segment >= 0) out.addForceAtPoint(kin, static_cast<std::size_t>(path[k].segment), p.a.data(), fa.data());
      if (path[k + 1].segment >= 0)
        out.addForceAtPoint(kin, static_cast<std::size_t>(path[k + 1].segment), p.b.data(), fb.data());
      if (p.wrapped && p.w >= 0) {
        const Eigen::Vector3d g1 = -fa, g2 = -fb;
        out.addForceAtPoint(kin, static_cast<std::size_t>(p.w), p.t1.data(), g1.data());
        out.addForceAtPoint(kin, static_cast<std::size_t>(p.w), p.t2.data(), g2.data());
      }
    }
  }
}

// --- the spindles between steps --------------------------------------------------------------

std::size_t MuscleBankBlock::stepStateSize() const {
  return ns_ == kStates ? 0 : 2 + 2 * kSpindle * p_.muscles.size();
}

void MuscleBankBlock::initialStepState(double* z) const {
  if (ns_ == kStates) return;
  const std::size_t n = p_.muscles.size();
  z[0] = z[1] = 0.0;
  for (std::size_t j = 0; j < n; ++j) {
    restingSpindle(j, z + 2 + kSpindle * j);
    restingSpindle(j, z + 2 + kSpindle * (n + j));
  }
}

std::vector<std::string> MuscleBankBlock::stepOutputNames() const {
  std::vector<std::string> n;
  if (ns_ == kStates) return n;
  for (const auto& m : p_.muscles)
    for (const char* k : {"intrafusal", "ia_f1", "ia_f2", "ia_f3"}) n.push_back(m.name + "." + k);
  return n;
}

void MuscleBankBlock::senseStepState(const EvalContext& ctx, const double* y) const {
  if (ns_ == kStates) {
    sense(ctx, y);
    return;
  }
  MuscleWorkspace& ws = workspaceOf<MuscleWorkspace>(ctx);
  for (std::size_t j = 0; j < p_.muscles.size(); ++j) {
    double L, Ld;
    pathLengthAndRate(p_.muscles[j], *ctx.kinematics, &L, &Ld);
    ws.x_sensed[j] = 0.05 * L / p_.muscles[j].params.l0;
    ws.xdot_sensed[j] = 0.05 * Ld / p_.muscles[j].params.l0;
  }
}

std::unique_ptr<BlockWorkspace> MuscleBankBlock::makeWorkspace() const {
  if (ns_ == kStates) return nullptr;
  auto ws = std::make_unique<MuscleWorkspace>();
  const std::size_t n = p_.muscles.size();
  for (auto* v : {&ws->x_a, &ws->i_a, &ws->x_b, &ws->i_b, &ws->x_sensed, &ws->xdot_sensed, &ws->x0, &ws->xdot0, &ws->x1,
                  &ws->xdot1, &ws->err})
    v->assign(n, 0.0);
  ws->rest.assign(n, 0);
  ws->s.assign(kSpindle * n, 0.0);
  ws->s_new.assign(kSpindle * n, 0.0);
  return ws;
}

// Adaptive steps over [t0, t1]: the first try spans the whole interval for every muscle, and
// each spindle whose error estimate is within spindle_tol keeps it; the others are stepped
// together from t0 by the usual controller for an order-2 pair (h·0.9/√err, within [0.2, 4]),
// their largest ratio to spindle_tol deciding. A step's stage drives are taken at t + γ·h and
// t + h: the extrafusal lengths from the cubic Hermite interpolant of the lengths and rates
// sensed at the ends of the span [t0, t_span] (the accepted CVODE step: two senses per step,
// whatever the sub-steps), the delayed fusimotor drive from the delay lines.
void MuscleBankBlock::advanceSpindles(StepSense& sense, const double* from, double t0, double t1, double t_span,
                                      double* to) const {
  const std::size_t n = p_.muscles.size();
  MuscleWorkspace& ws = workspaceOf<MuscleWorkspace>(sense.at(t0));
  std::copy(ws.x_sensed.begin(), ws.x_sensed.end(), ws.x0.begin());
  std::copy(ws.xdot_sensed.begin(), ws.xdot_sensed.end(), ws.xdot0.begin());
  sense.at(t_span);
  std::copy(ws.x_sensed.begin(), ws.x_sensed.end(), ws.x1.begin());
  std::copy(ws.xdot_sensed.begin(), ws.xdot_sensed.end(), ws.xdot1.begin());
  std::copy(from, from + kSpindle * n, ws.s.begin());
  const double H = t_span - t0;
  std::size_t* rest = ws.rest.data();
  std::size_t m = n;  // the muscles stepped: rest[0, m)
  for (std::size_t j = 0; j < n; ++j) rest[j] = j;
  const auto drive = [&](double t, double* x, double* i) {
    // Hermite basis on τ = (t − t0)/H (a span of 0: the sensed value).
    const double tau = H > 0 ? (t - t0) / H : 1.0, tau2 = tau * tau, tau3 = tau2 * tau;
    const double h00 = 2 * tau3 - 3 * tau2 + 1, h10 = (tau3 - 2 * tau2 + tau) * H;
    const double h01 = -2 * tau3 + 3 * tau2, h11 = (tau3 - tau2) * H;
    const EvalContext& ctx = sense.readsAt(t);
    for (std::size_t r = 0; r < m; ++r) {
      const std::size_t j = rest[r];
      x[j] = h00 * ws.x0[j] + h10 * ws.xdot0[j] + h01 * ws.x1[j] + h11 * ws.xdot1[j];
      i[j] = fusimotor(ctx.delayed[2 * j], ctx.delayed[2 * j + 1]);
    }
  };
  // One step of the muscles in rest[0, m) from t to tb: their new states into s_new, the
  // errors' ratios to spindle_tol into err_j (per muscle).
  const auto stepAll = [&](double t, double tb) {
    const double h = tb - t;
    drive(t + muscles::kSpindleSdirkGamma * h, ws.x_a.data(), ws.i_a.data());
    drive(tb, ws.x_b.data(), ws.i_b.data());
    for (std::size_t r = 0; r < m; ++r) {
      const std::size_t j = rest[r];
      ws.err[j] = muscles::spindleStep(p_.spindle, ws.s.data() + kSpindle * j, h, ws.x_a[j], ws.i_a[j], ws.x_b[j],
                                       ws.i_b[j], ws.s_new.data() + kSpindle * j) /
                  p_.spindle_tol;
    }
  };
  const auto accept = [&](std::size_t j) {
    std::copy(ws.s_new.begin() + static_cast<std::ptrdiff_t>(kSpindle * j),
              ws.s_new.begin() + static_cast<std::ptrdiff_t>(kSpindle * (j + 1)),
              ws.s.begin() + static_cast<std::ptrdiff_t>(kSpindle * j));
  };
  double t = t0, h = t1 - t0;
  if (t < t1) {
    // The whole interval for every muscle; those within the tolerance are done.
    stepAll(t0, t1);
    double err = 0;
    std::size_t kept = 0;
    for (std::size_t r = 0; r < m; ++r) {
      const std::size_t j = rest[r];
      if (ws.err[j] <= 1.0) {
        accept(j);
      } else {
        err = std::max(err, ws.err[j]);
        rest[kept++] = j;
      }
    }
    m = kept;
    if (m == 0) t = t1;
    h *= err > 0 ? std::clamp(0.9 / std::sqrt(err), 0.2, 4.0) : 4.0;
  }
  for (int tries = 0; t < t1; ++tries) {
    if (tries > 100000) throw std::runtime_error("muscles: the spindles' between-step integration did not reach the step's end");
    const bool last = t + h >= t1 || t1 - (t + h) <= 1e-12 * (t1 - t0);
    const double tb = last ? t1 : t + h;
    h = tb - t;
    stepAll(t, tb);
    double err = 0;
    for (std::size_t r = 0; r < m; ++r) err = std::max(err, ws.err[rest[r]]);
    if (err <= 1.0) {
      for (std::size_t r = 0; r < m; ++r) accept(rest[r]);
      t = tb;
    }
    h *= err > 0 ? std::clamp(0.9 / std::sqrt(err), 0.2, 4.0) : 4.0;
  }
  std::copy(ws.s.begin(), ws.s.end(), to);
}

void MuscleBankBlock::advanceStepState(StepSense& sense, double t, double* z) const {
  if (ns_ == kStates) return;
  if (t < z[1]) throw std::logic_error("muscles: between-step states advanced backwards in time");
  const std::size_t m = kSpindle * p_.muscles.size();
  double* prev = z + 2;
  double* cur = prev + m;
  std::copy(cur, cur + m, prev);
  z[0] = z[1];
  advanceSpindles(sense, prev, z[0], t, t, cur);
  z[1] = t;
}

// A sample at t in [t_prev, t_cur]: the same steps from t_prev to t; at t = t_cur the state
// advanced to, bit for bit.
void MuscleBankBlock::sampleStepState(StepSense& sense, double t, const double* z, double* row) const {
  if (ns_ == kStates) return;
  advanceSpindles(sense, z + 2, z[0], std::max(t, z[0]), z[1], row);
}

}  // namespace fetalsim::dynamics
