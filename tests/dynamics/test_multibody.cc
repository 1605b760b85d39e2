// The Simbody tree and its intrinsic forces: joint limits are the exact gradient of their
// potential (so a limited passive tree conserves energy without damping) and vanish inside
// their range; a hanging body at rest stays at rest (force balance); small oscillations of a
// pendulum have the period 2π·sqrt(L/g).
#include <doctest/doctest.h>

#include <cmath>
#include <memory>
#include <random>
#include <vector>

#include "dynamics/cvode_driver.h"
#include "dynamics/engine.h"
#include "dynamics/multibody.h"

using namespace fetalsim::dynamics;

namespace {

Segment ballSegment(double swing, double twist) {
  Segment s;
  s.name = "ball";
  s.mass = 1;
  s.com = {0, 0, -0.1};
  s.inertia = Eigen::Vector3d(0.01, 0.01, 0.002).asDiagonal();
  s.joint = JointType::Ball;
  s.limits.enabled = true;
  s.limits.max_swing = swing;
  s.limits.min_twist = -twist;
  s.limits.max_twist = twist;
  s.limits.stiffness = 3.0;
  s.limits.damping = 0.0;
  return s;
}

// Generalized force conjugate to u for a ball joint: the torque in F. Its work on a small
// rotation dθ (in F) must equal -dV: force(q, f) fills f, potential(q) is V.
template <class Force, class Potential>
void checkBallGradientOf(const Force& force, const Potential& potential, const double* q) {
  ForceBuffer f("forces", 3, 1);
  force(q, f);
  const double h = 1e-6;
  for (int axis = 0; axis < 3; ++axis) {
    // q' = (1, dθ/2) ⊗ q for dθ = ±h along the axis (rotation of M in F, expressed in F).
    double dq[2][4];
    for (int sgn = 0; sgn < 2; ++sgn) {
      double a[3] = {0, 0, 0};
      a[axis] = (sgn ? -h : h) / 2;
      const double w = q[0], x = q[1], y = q[2], z = q[3];
      dq[sgn][0] = w - (a[0] * x + a[1] * y + a[2] * z);
      dq[sgn][1] = x + w * a[0] + (a[1] * z - a[2] * y);
      dq[sgn][2] = y + w * a[1] + (a[2] * x - a[0] * z);
      dq[sgn][3] = z + w * a[2] + (a[0] * y - a[1] * x);
    }
    const double dV = (potential(dq[0]) - potential(dq[1])) / (2 * h);
    // Central difference with h = 1e-6: truncation ~h², rounding ~1e-16·V/h, both < 1e-10.
    CHECK(std::abs(f.mobility[axis] + dV) <= 1e-8 + 1e-6 * std::abs(dV));
  }
}

void checkBallGradient(const Multibody& mb, const double* q) {
  const std::vector<double> u(3, 0.0);
  checkBallGradientOf([&](const double* qq, ForceBuffer& f) { mb.limitForces(qq, u.data(), f); },
                      [&](const double* qq) { return mb.limitPotential(qq); }, q);
}

// A passive tree (no blocks) integrated by CVODE from its initial state.
struct TreeRun {
  Engine e;
  Workspace ws;
  DelayBank none;
  std::unique_ptr<CvodeDriver> d;
  TreeRun(const BodyDescription& b, double rtol, double atol)
      : e(std::make_unique<Multibody>(b)), ws((e.finalize(), e.makeWorkspace())), none(e.makeDelayBank(0.01)) {
    std::mt19937_64 rng(1);
    std::vector<double> y(e.stateSize());
    e.initialState(rng, y.data());
    SolverOptions opt;
    opt.rtol = rtol;
    opt.atol = atol;
    d = std::make_unique<CvodeDriver>(y.size(), opt, [this](double t, const double* yy, double* yd) {
      e.evaluate(t, yy, none, nullptr, ws, yd);
      return 0;
    });
    d->reinit(0, y.data());
  }
  /// The state at t (steps until a step ends exactly there).
  const double* to(double t) {
    do d->step(t);
    while (!d->reachedStop());
    return d->y();
  }
};

}  // namespace

TEST_CASE("ball-joint limits: zero inside, the gradient of k·δ³/3 outside") {
  BodyDescription b;
  b.segments.push_back(ballSegment(0.5, 0.4));
  Multibody mb(b);
  std::vector<double> u(3, 0.0);
  // Inside the cone and the twist range: no force.
  {
    Eigen::Quaterniond qe(Eigen::AngleAxisd(0.3, Eigen::Vector3d(1, 1, 0).normalized()));
    double q[4] = {qe.w(), qe.x(), qe.y(), qe.z()};
    ForceBuffer f("limits", 3, 1);
    mb.limitForces(q, u.data(), f);
    CHECK(f.mobility[0] == 0.0);
    CHECK(f.mobility[1] == 0.0);
    CHECK(f.mobility[2] == 0.0);
    CHECK(mb.limitPotential(q) == 0.0);
  }
  // Beyond the swing limit, beyond the twist limit, and beyond both.
  const Eigen::Quaterniond cases[] = {
      Eigen::Quaterniond(Eigen::AngleAxisd(0.8, Eigen::Vector3d(0.3, 1, 0).normalized())),
      Eigen::Quaterniond(Eigen::AngleAxisd(0.7, Eigen::Vector3d::UnitZ())),
      Eigen::Quaterniond(Eigen::AngleAxisd(0.9, Eigen::Vector3d::UnitZ())) *
          Eigen::Quaterniond(Eigen::AngleAxisd(0.75, Eigen::Vector3d(1, -0.2, 0).normalized())),
  };
  for (const auto& qe : cases) {
    double q[4] = {qe.w(), qe.x(), qe.y(), qe.z()};
    CHECK(mb.limitPotential(q) > 0.0);
    checkBallGradient(mb, q);
  }
}

// A ball joint with an elliptic swing limit about the twist axis k: bounds (lower, upper) about
// the axes k + 1 and k + 2 (mod 3), twist within ±twist.
Segment ellipticSegment(int k, Eigen::Vector2d lower, Eigen::Vector2d upper, double twist) {
  Segment s = ballSegment(0, twist);
  s.limits.elliptic_swing = true;
  s.limits.twist_axis = k;
  s.limits.swing_lower = lower;
  s.limits.swing_upper = upper;
  return s;
}

TEST_CASE("elliptic swing limits: the depth along each direction, zero inside, the gradient of k·δ³/3") {
  const Eigen::Vector2d lower(-0.4, -1.2), upper(1.1, 0.3);
  const double twist = 0.5, k = 3.0;
  for (int axis = 0; axis < 3; ++axis) {
    CAPTURE(axis);
    BodyDescription b;
    b.segments.push_back(ellipticSegment(axis, lower, upper, twist));
    Multibody mb(b);
    const Eigen::Vector3d e1 = Eigen::Vector3d::Unit((axis + 1) % 3), e2 = Eigen::Vector3d::Unit((axis + 2) % 3),
                          ez = Eigen::Vector3d::Unit(axis);
    auto potentialAt = [&](const Eigen::Quaterniond& qe) {
      double q[4] = {qe.w(), qe.x(), qe.y(), qe.z()};
      return mb.limitPotential(q);
    };
    // A swing φ along the direction at angle α from e1 (towards e2): the limit there is the
    // quarter ellipse's radius 1/sqrt(cos²α/A1² + sin²α/A2²), A the bounds on that side.
    for (double alpha : {0.0, 0.7, M_PI / 2, 2.0, M_PI, 4.0, 3 * M_PI / 2, 5.5}) {
      CAPTURE(alpha);
      const double c = std::cos(alpha), sn = std::sin(alpha);
      const double A1 = c > 0 ? upper[0] : -lower[0], A2 = sn > 0 ? upper[1] : -lower[1];
      const double lim = 1 / std::sqrt(c * c / (A1 * A1) + sn * sn / (A2 * A2));
      const Eigen::Vector3d n = c * e1 + sn * e2;
      CHECK(potentialAt(Eigen::Quaterniond(Eigen::AngleAxisd(0.98 * lim, n))) == 0.0);
      const double over = std::min(lim + 0.2, 3.0);
      const double expect = k * std::pow(over - lim, 3) / 3;
      CHECK(potentialAt(Eigen::Quaterniond(Eigen::AngleAxisd(over, n))) == doctest::Approx(expect).epsilon(1e-9));
    }
    // Pure twist: the twist limits, whatever the swing bounds.
    CHECK(potentialAt(Eigen::Quaterniond(Eigen::AngleAxisd(0.45, ez))) == 0.0);
    CHECK(potentialAt(Eigen::Quaterniond(Eigen::AngleAxisd(-0.7, ez))) == doctest::Approx(k * std::pow(0.2, 3) / 3).epsilon(1e-9));
    // The force is the potential's gradient past the swing limit, the twist limit, both, and
    // far along the range: a swing of 170° and a twist of 89°, where x-y-z Euler angles about
    // this axis would be singular.
    BodyDescription wide;
    wide.segments.push_back(ellipticSegment(axis, Eigen::Vector2d(-0.2, -0.2), Eigen::Vector2d(2.9, 2.9), 1.5));
    Multibody mbw(wide);
    const Eigen::Quaterniond cases[] = {
        Eigen::Quaterniond(Eigen::AngleAxisd(1.0, (0.3 * e1 + e2).normalized())),
        Eigen::Quaterniond(Eigen::AngleAxisd(0.8, -e1 + 0.5 * e2)),
        Eigen::Quaterniond(Eigen::AngleAxisd(0.9, ez)) * Eigen::Quaterniond(Eigen::AngleAxisd(1.4, (e1 - 0.2 * e2).normalized())),
        Eigen::Quaterniond(Eigen::AngleAxisd(-0.65, ez)) * Eigen::Quaterniond(Eigen::AngleAxisd(0.5, (-e1 - e2).normalized())),
    };
    for (const auto& qe : cases) {
      double q[4] = {qe.w(), qe.x(), qe.y(), qe.z()};
      CHECK(mb.limitPotential(q) > 0.0);
      checkBallGradient(mb, q);
    }
    const Eigen::Quaterniond far[] = {
        Eigen::Quaterniond(Eigen::AngleAxisd(89 * M_PI / 180, ez)) * Eigen::Quaterniond(Eigen::AngleAxisd(-0.5, e1)),
        Eigen::Quaterniond(Eigen::AngleAxisd(170 * M_PI / 180, (-e1 + 0.1 * e2).normalized())),
        Eigen::Quaterniond(Eigen::AngleAxisd(1.6, ez)) * Eigen::Quaterniond(Eigen::AngleAxisd(170 * M_PI / 180, (e1 - e2).normalized())),
    };
    for (const auto& qe : far) {
      double q[4] = {qe.w(), qe.x(), qe.y(), qe.z()};
      CHECK(mbw.limitPotential(q) > 0.0);
      checkBallGradient(mbw, q);
    }
  }
}

TEST_CASE("pin limit force is C1 at the limit and pushes back") {
  BodyDescription b;
  Segment s;
  s.name = "pin";
  s.com = {0, -0.1, 0};
  s.inertia = Eigen::Matrix3d::Identity() * 1e-3;
  s.limits.enabled = true;
  s.limits.lower[0] = -0.5;
  s.limits.upper[0] = 0.5;
  s.limits.stiffness = 10;
  s.limits.damping = 1;
  b.segments.push_back(s);
  Multibody mb(b);
  auto force = [&](double angle, double rate) {
    ForceBuffer f("l", 1, 1);
    mb.limitForces(&angle, &rate, f);
    return f.mobility[0];
  };
  CHECK(force(0.5, 0.0) == 0.0);
  CHECK(force(0.5 + 1e-4, 0.0) == doctest::Approx(-10 * 1e-8));  // k·δ²: no kink at onset
  CHECK(force(0.6, 0.0) == doctest::Approx(-10 * 0.01));
  CHECK(force(-0.6, 0.0) == doctest::Approx(10 * 0.01));
  CHECK(force(0.6, 2.0) == doctest::Approx(-(10 * 0.01 + 1 * 0.1 * 2.0)));
  CHECK(force(0.6, -50.0) == 0.0);  // leaving fast: the damping never pulls
}

TEST_CASE("a body hanging straight down at rest stays at rest (force balance)") {
  BodyDescription b;
  b.gravity = {0, 0, -9.81};
  for (int i = 0; i < 3; ++i) {
    Segment s;
    s.name = "s" + std::to_string(i);
    s.parent = i - 1;
    s.mass = 0.2;
    s.com = {0, 0, -0.05};
    s.inertia = Eigen::Vector3d(1e-4, 1e-4, 2e-5).asDiagonal();
    s.joint = JointType::Ball;
    if (i > 0) s.X_PF.translation() = Eigen::Vector3d(0, 0, -0.1);
    b.segments.push_back(s);
  }
  Engine e(std::make_unique<Multibody>(b));
  e.finalize();
  std::mt19937_64 rng(3);
  std::vector<double> y(e.stateSize()), yd(e.stateSize());
  e.initialState(rng, y.data());
  Workspace ws = e.makeWorkspace();
  DelayBank none = e.makeDelayBank(0.01);
  e.evaluate(0.0, y.data(), none, nullptr, ws, yd.data());
  for (double v : yd) CHECK(std::abs(v) < 1e-12);
  // The gravity buffer holds the weight of every segment.
  double fz = 0;
  for (std::size_t i = 0; i < 3; ++i) fz += ws.gravity.body[6 * i + 5];
  CHECK(fz == doctest::Approx(-3 * 0.2 * 9.81));
}

TEST_CASE("small oscillations of a pendulum have the period 2π·sqrt(L/g)") {
  BodyDescription b;
  b.gravity = {0, -9.81, 0};
  Segment s;
  s.name = "p";
  s.com = {0, -0.7, 0};
  s.inertia.setZero();
  s.initial_angles[0] = 1e-4;
  b.segments.push_back(s);
  TreeRun run(b, 1e-11, 1e-16);
  const double T = 2 * M_PI * std::sqrt(0.7 / 9.81);
  const double* y = run.to(T);
  // After one small-angle period the angle is back to 1e-4 (amplitude error O(θ0²) ≈ 1e-9).
  CHECK(y[0] == doctest::Approx(1e-4).epsilon(1e-6));
}

TEST_CASE("a ball joint's rotational spring is the gradient of ½k|φ|², φ the rotation from its rest") {
  BodyDescription b;
  Segment s = ballSegment(M_PI, M_PI);
  s.limits.enabled = false;
  BallSpring sp;
  sp.stiffness = 0.7;
  sp.rest = Eigen::Quaterniond(Eigen::AngleAxisd(0.6, Eigen::Vector3d(1, -2, 0.5).normalized()));
  s.ball_springs.push_back(sp);
  b.segments.push_back(s);
  Multibody mb(b);
  std::mt19937_64 rng(11);
  std::normal_distribution<double> g;
  for (int trial = 0; trial < 6; ++trial) {
    // Random rotations up to about 150° from the rest, and the rest itself (no torque there).
    Eigen::Quaterniond r = sp.rest;
    if (trial > 0) {
      const Eigen::Vector3d axis = Eigen::Vector3d(g(rng), g(rng), g(rng)).normalized();
      r = sp.rest * Eigen::Quaterniond(Eigen::AngleAxisd(0.45 * trial, axis));
    }
    const double q[4] = {r.w(), r.x(), r.y(), r.z()};
    const std::vector<double> u(3, 0.0);
    checkBallGradientOf([&](const double* qq, ForceBuffer& f) { mb.springForces(qq, u.data(), f); },
                        [&](const double* qq) { return mb.springPotential(qq); }, q);
    if (trial == 0) {
      ForceBuffer f("springs", 3, 1);
      mb.springForces(q, u.data(), f);
      for (int axis = 0; axis < 3; ++axis) CHECK(std::abs(f.mobility[axis]) < 1e-15);
    }
    // The damping adds −c·u, the joint's angular velocity in F.
    BodyDescription bd = b;
    bd.segments[0].ball_springs[0].damping = 0.1;
    Multibody mbd(bd);
    const double w[3] = {1.0, -2.0, 0.5};
    ForceBuffer fd("springs", 3, 1), f0("springs", 3, 1);
    mbd.springForces(q, w, fd);
    mb.springForces(q, w, f0);
    for (int axis = 0; axis < 3; ++axis) CHECK(fd.mobility[axis] - f0.mobility[axis] == doctest::Approx(-0.1 * w[axis]));
  }
}

TEST_CASE("a ball spring about a principal axis swings as θ0·cos(ωt), ω = sqrt(k/I), at 115°") {
  // No gravity, the centre of mass on the joint: R = R₀·exp(θ·[x]) stays on that axis (a
  // principal axis of the body), and I·θ̈ = −k·θ exactly at any amplitude.
  BodyDescription b;
  Segment s;
  s.name = "rotor";
  s.joint = JointType::Ball;
  s.mass = 1;
  s.com.setZero();
  const double Ix = 2e-3, k = 0.5, theta0 = 2.0;
  s.inertia = Eigen::Vector3d(Ix, 3e-3, 4e-3).asDiagonal();
  BallSpring sp;
  sp.stiffness = k;
  sp.rest = Eigen::Quaterniond(Eigen::AngleAxisd(0.7, Eigen::Vector3d(0, 1, 1).normalized()));
  s.ball_springs.push_back(sp);
  const Eigen::AngleAxisd start(sp.rest * Eigen::Quaterniond(Eigen::AngleAxisd(theta0, Eigen::Vector3d::UnitX())));
  s.initial_rotation = start.angle() * start.axis();
  b.segments.push_back(s);
  TreeRun run(b, 1e-11, 1e-13);
  const double w = std::sqrt(k / Ix);
  for (double t : {0.3, 0.61, 1.7}) {
    const double* q = run.to(t);
    const Eigen::Quaterniond r(q[0], q[1], q[2], q[3]);
    const Eigen::AngleAxisd rel(sp.rest.conjugate() * r.normalized());
    // The rotation stays about the body's x axis, by the signed angle θ0·cos(ωt).
    const double theta = rel.angle() * (rel.axis().x() >= 0 ? 1 : -1);
    CHECK(std::abs(std::abs(rel.axis().x()) - 1) < 1e-7);
    CHECK(theta == doctest::Approx(theta0 * std::cos(w * t)).epsilon(1e-6).scale(theta0));
  }
}

TEST_CASE("the tree's own forward kinematics gives Simbody's poses and velocities, every joint type") {
  // A tree with each joint type, branched (two children on one segment), with joint frames
  // rotated and offset, at random q (quaternions not normalised: both normalise) and u. The
  // two compute the same products in other orders: they agree to rounding, 1e-14 at these
  // sizes (lengths 0.1-1 m, speeds up to 10 rad/s); a wrong axis or sign is 1e-2 or more.
  std::mt19937_64 rng(7);
  std::uniform_real_distribution<double> U(-1, 1);
  const auto frame = [&] {
    Eigen::Isometry3d X = Eigen::Isometry3d::Identity();
    X.linear() = Eigen::AngleAxisd(3 * U(rng), Eigen::Vector3d(U(rng), U(rng), U(rng)).normalized()).toRotationMatrix();
    X.translation() = 0.3 * Eigen::Vector3d(U(rng), U(rng), U(rng));
    return X;
  };
  BodyDescription body;
  const JointType types[] = {JointType::Free, JointType::Ball, JointType::Universal, JointType::Pin,
                             JointType::Weld, JointType::Ball, JointType::Universal, JointType::Pin};
  const int parents[] = {-1, 0, 1, 2, 1, 4, 0, 6};
  for (int i = 0; i < 8; ++i) {
    Segment s;
    s.name = "s" + std::to_string(i);
    s.parent = parents[i];
    s.joint = types[i];
    s.mass = 1;
    s.inertia = Eigen::Vector3d(0.02, 0.03, 0.01).asDiagonal();
    s.X_PF = frame();
    s.X_BM = frame();
    body.segments.push_back(s);
  }
  const Multibody mb(body);
  auto scratch = mb.makeScratch();
  BodyKinematics simbody, own;
  simbody.resize(mb.segments());
  own.resize(mb.segments());
  std::vector<double> q(mb.nq()), u(mb.nu()), qdot(mb.nq());
  double worst_p = 0, worst_R = 0, worst_w = 0, worst_v = 0, scale_v = 0;
  for (int trial = 0; trial < 20; ++trial) {
    for (double& x : q) x = U(rng);
    for (double& x : u) x = 10 * U(rng);
    mb.setPositions(*scratch, 0.0, q.data(), simbody);
    mb.setVelocities(*scratch, u.data(), simbody, qdot.data());
    mb.forwardKinematics(q.data(), u.data(), own);
    for (std::size_t k = 0; k < simbody.R.size(); ++k) worst_R = std::max(worst_R, std::abs(simbody.R[k] - own.R[k]));
    for (std::size_t k = 0; k < simbody.p.size(); ++k) {
      worst_p = std::max(worst_p, std::abs(simbody.p[k] - own.p[k]));
      worst_w = std::max(worst_w, std::abs(simbody.w[k] - own.w[k]));
      worst_v = std::max(worst_v, std::abs(simbody.v[k] - own.v[k]));
      scale_v = std::max(scale_v, std::abs(simbody.v[k]));
    }
  }
  CHECK(scale_v > 1);  // the velocities are not trivially small
  CHECK(worst_R < 1e-14);
  CHECK(worst_p < 1e-14);
  CHECK(worst_w < 1e-13);
  CHECK(worst_v < 1e-13);
}
