// Simbody side of the engine. This translation unit is the only one in dynamics/ that includes
// Simbody.h (it costs about 5 s to compile, and SimTK's catch-all operators must not meet
// Eigen's at namespace scope: DESIGN.md pitfall 4, so every SimTK name is qualified).
#include "dynamics/multibody.h"

#include <Simbody.h>

#include <algorithm>
#include <cmath>
#include <sstream>
#include <stdexcept>

namespace fetalsim::dynamics {

namespace {

SimTK::Vec3 toSimTK(const Eigen::Vector3d& v) { return SimTK::Vec3(v.x(), v.y(), v.z()); }

SimTK::Transform toSimTK(const Eigen::Isometry3d& X) {
  const Eigen::Matrix3d& R = X.linear();
  SimTK::Mat33 M;
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) M(i, j) = R(i, j);
  return SimTK::Transform(SimTK::Rotation(M, true), toSimTK(X.translation()));
}

// Smooth one-sided restoring magnitude for a limit violated by delta >= 0 with rate ddelta:
// max(0, k·δ² + c·δ·δ̇) (C¹ at δ = 0; the damping part never pulls).
double limitMagnitude(double k, double c, double delta, double ddelta) {
  return std::max(0.0, k * delta * delta + c * delta * ddelta);
}

// The generalized force along a coordinate x (rate ẋ) of limits [lo, hi], and their potential.
double rangeLimitForce(const JointLimits& L, double x, double lo, double hi, double rate) {
  if (x > hi) return -limitMagnitude(L.stiffness, L.damping, x - hi, rate);
  if (x < lo) return limitMagnitude(L.stiffness, L.damping, lo - x, -rate);
  return 0.0;
}
double rangeLimitPotential(const JointLimits& L, double x, double lo, double hi) {
  auto cube = [&](double d) { return L.stiffness * d * d * d / 3.0; };
  return (x > hi ? cube(x - hi) : 0.0) + (x < lo ? cube(lo - x) : 0.0);
}

// Swing angle φ (between F's and M's z axes) of the unit quaternion (w, x, y, z) and its
// gradient with respect to a rotation increment of M in F (expressed in F): dφ = g·dθ.
double swingAngle(const double* q, double* g) {
  const double w = q[0], x = q[1], y = q[2], z = q[3];
  const double zx = 2 * (x * z + w * y), zy = 2 * (y * z - w * x), zz = 1 - 2 * (x * x + y * y);
  const double phi = std::acos(std::clamp(zz, -1.0, 1.0));
  const double s = std::sin(phi);
  // z_F × z_M = (-zy, zx, 0); |z_F × z_M| = sin φ.
  if (s > 1e-12) {
    g[0] = -zy / s;
    g[1] = zx / s;
  } else {
    g[0] = g[1] = 0;
  }
  g[2] = 0;
  return phi;
}

// Twist angle ψ about z in the swing-twist decomposition of the unit quaternion, wrapped to
// (-π, π], and its gradient (dψ = g·dθ, dθ in F). Returns false where the twist is undefined
// (swing of π).
bool twistAngle(const double* q, double* psi, double* g) {
  const double w = q[0], x = q[1], y = q[2], z = q[3];
  const double n2 = w * w + z * z;
  if (n2 < 1e-12) return false;
  double a = 2 * std::atan2(z, w);
  if (a > M_PI) a -= 2 * M_PI;
  if (a <= -M_PI) a += 2 * M_PI;
  *psi = a;
  g[0] = (w * y + z * x) / n2;
  g[1] = (z * y - w * x) / n2;
  g[2] = 1.0;
  return true;
}

// The unit quaternion q in the frame whose z axis is F's axis k (x' = axis k + 1, y' = axis
// k + 2, z' = axis k, mod 3: a cyclic permutation, so a rotation), and a gradient in that
// frame back in F.
void toAxisFrame(const double* q, int k, double* qp) {
  qp[0] = q[0];
  qp[1] = q[1 + (k + 1) % 3];
  qp[2] = q[1 + (k + 2) % 3];
  qp[3] = q[1 + k];
}
void fromAxisFrame(const double* gp, int k, double* g) {
  g[(k + 1) % 3] = gp[0];
  g[(k + 2) % 3] = gp[1];
  g[k] = gp[2];
}

// Depth δ = φ − φ_lim(n) of the swing beyond an elliptic limit about the twist axis z of the
// unit quaternion q (all in the twist axis's frame), and its gradient g (dδ = g·dθ). The swing
// takes z to b = R·z: φ = acos(c), c = b_z, along n = v/|v|, v = z × b = (−b_y, b_x, 0). The
// limit in the direction n is φ_lim = 1/r(n), r² = (n_x/A_x)² + (n_y/A_y)², A the bound on
// n's side. With db = dθ × b: dc = (b × z)·dθ and dv = c·dθ − b·(z·dθ), so
// g = c·∇_v δ − z·(b·∇_v δ) − (b × z)/sin φ, where ∇_v δ = (∇r − r·n)/(r²·sin φ). Returns a
// negative δ (and no g) inside the limit, and within 1e-12 of zero swing.
double ellipticSwingDepth(const double* q, const Eigen::Vector2d& lower, const Eigen::Vector2d& upper, double* g) {
  const double w = q[0], x = q[1], y = q[2], z = q[3];
  const double bx = 2 * (x * z + w * y), by = 2 * (y * z - w * x), c = 1 - 2 * (x * x + y * y);
  const double s = std::hypot(bx, by);
  if (s < 1e-12) return -1.0;  // no swing, or a swing of π (no direction; the twist is undefined)
  const double phi = std::atan2(s, c);
  const double n0 = -by / s, n1 = bx / s;
  const double A0 = n0 > 0 ? upper[0] : -lower[0], A1 = n1 > 0 ? upper[1] : -lower[1];
  const double r = std::sqrt((n0 / A0) * (n0 / A0) + (n1 / A1) * (n1 / A1));
  const double delta = phi - 1 / r;
  if (delta <= 0) return delta;
  const double gr0 = n0 / (A0 * A0 * r), gr1 = n1 / (A1 * A1 * r);
  const double dv0 = (gr0 - r * n0) / (r * r * s), dv1 = (gr1 - r * n1) / (r * r * s);
  // b × z = (b_y, −b_x, 0)
  g[0] = c * dv0 - by / s;
  g[1] = c * dv1 + bx / s;
  g[2] = -(bx * dv0 + by * dv1);
  return delta;
}

// x-y-z Euler angles (a, b, c) of the unit quaternion's rotation R = Rx(a)·Ry(b)·Rz(c), and
// their gradients with respect to a rotation increment of M in F (dθ in F): row k of N⁻¹,
// where ω = N·(ȧ, ḃ, ċ) with N = [x, Rx(a)·y, Rx(a)·Ry(b)·z]. Valid for |b| < π/2.
void eulerXyz(const double* q, double* angles, double g[3][3]) {
  const double w = q[0], x = q[1], y = q[2], z = q[3];
  const double r00 = 1 - 2 * (y * y + z * z), r01 = 2 * (x * y - w * z), r02 = 2 * (x * z + w * y);
  const double r12 = 2 * (y * z - w * x), r22 = 1 - 2 * (x * x + y * y);
  const double a = std::atan2(-r12, r22), b = std::asin(std::clamp(r02, -1.0, 1.0)), c = std::atan2(-r01, r00);
  angles[0] = a;
  angles[1] = b;
  angles[2] = c;
  const double sa = std::sin(a), ca = std::cos(a), cb = std::max(std::cos(b), 1e-9), tb = std::sin(b) / cb;
  const double rows[3][3] = {{1, sa * tb, -ca * tb}, {0, ca, sa}, {0, -sa / cb, ca / cb}};
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) g[i][j] = rows[i][j];
}

// The unit quaternion of a ball joint's q (Simbody normalises it when it uses it).
void unitQuaternion(const double* q, double* qn) {
  const double norm = std::sqrt(q[0] * q[0] + q[1] * q[1] + q[2] * q[2] + q[3] * q[3]);
  for (int k = 0; k < 4; ++k) qn[k] = q[k] / norm;
}

struct Coordinates {
  std::size_t q0 = 0, nq = 0, u0 = 0, nu = 0;
};

// The rotation vector φ of R₀ᵀ·R for a ball joint's q (R) and the rest R₀, |φ| ≤ π.
Eigen::Vector3d ballSpringRotation(const double* q, const Eigen::Quaterniond& rest) {
  double qn[4];
  unitQuaternion(q, qn);
  Eigen::Quaterniond e = rest.conjugate() * Eigen::Quaterniond(qn[0], qn[1], qn[2], qn[3]);
  if (e.w() < 0) e.coeffs() = -e.coeffs();  // the shorter way round
  const Eigen::Vector3d v = e.vec();
  const double s = v.norm();
  // φ = θ·v/|v| with θ = 2·atan2(|v|, w); near the rest θ/|v| → 2/w.
  return (s > 1e-300 ? 2 * std::atan2(s, e.w()) / s : 2 / e.w()) * v;
}

}  // namespace

// The intrinsic forces of the tree as a Simbody force element, used only when a Simbody
// integrator (CPodes) advances a copy of the tree itself (integrateWithCPodes). The engine's RHS
// applies the same forces through its own buffers.
class IntrinsicForceImpl : public SimTK::Force::Custom::Implementation {
 public:
  IntrinsicForceImpl(const Multibody& mb, const std::vector<SimTK::MobilizedBody>& mobods)
      : mb_(mb), mobods_(mobods) {}
  void calcForce(const SimTK::State& state, SimTK::Vector_<SimTK::SpatialVec>& bodyForces,
                 SimTK::Vector_<SimTK::Vec3>&, SimTK::Vector& mobilityForces) const override;
  SimTK::Real calcPotentialEnergy(const SimTK::State& state) const override;

 private:
  const Multibody& mb_;
  const std::vector<SimTK::MobilizedBody>& mobods_;
};

// The engine's system has the tree alone, no force subsystem: the RHS passes every force to
// calcAccelerationIgnoringConstraints itself, and a GeneralForceSubsystem (even with its one
// force disabled) cost 4.7 % of an RHS evaluation of the 5-segment chain in its Dynamics stage
// (callgrind). integrateWithCPodes builds its own copy of the tree with the forces.
struct Multibody::Impl {
  BodyDescription body;
  SimTK::MultibodySystem system;
  SimTK::SimbodyMatterSubsystem matter{system};
  std::vector<SimTK::MobilizedBody> mobods;  // segment i -> mobilized body index i + 1
  std::vector<Coordinates> coords;
  // Per segment, for forwardKinematics(): X_PF and X_MB = X_BM⁻¹ (row-major R, then p).
  struct Frames {
    double R_PF[9], p_PF[3], R_MB[9], p_MB[3];
  };
  std::vector<Frames> frames;
  SimTK::State default_state;
  std::size_t nq = 0, nu = 0;
};

struct Multibody::Scratch {
  SimTK::State state;
  SimTK::Vector mobility;
  SimTK::Vector_<SimTK::SpatialVec> body_forces;
  SimTK::Vector udot;
  SimTK::Vector_<SimTK::SpatialVec> A_GB;
  SimTK::Vector u_in, qdot_out;  // multiplyByN
};

namespace {
// The description's segments as mobilized bodies of `matter`, in segment order.
void addSegments(const BodyDescription& body, SimTK::SimbodyMatterSubsystem& matter,
                 std::vector<SimTK::MobilizedBody>& mobods) {
  for (const Segment& s : body.segments) {
    SimTK::Mat33 I;
    for (int i = 0; i < 3; ++i)
      for (int j = 0; j < 3; ++j) I(i, j) = s.inertia(i, j);
    const SimTK::Vec3 com = toSimTK(s.com);
    const SimTK::Inertia I_com(I);
    const SimTK::MassProperties mp(s.mass, com, I_com.shiftFromMassCenter(com, s.mass));
    const SimTK::Body::Rigid info(mp);
    SimTK::MobilizedBody& parent =
        s.parent < 0 ? matter.updGround() : mobods[static_cast<std::size_t>(s.parent)];
    const SimTK::Transform X_PF = toSimTK(s.X_PF), X_BM = toSimTK(s.X_BM);
    switch (s.joint) {
      case JointType::Weld: mobods.push_back(SimTK::MobilizedBody::Weld(parent, X_PF, info, X_BM)); break;
      case JointType::Pin: mobods.push_back(SimTK::MobilizedBody::Pin(parent, X_PF, info, X_BM)); break;
      case JointType::Universal:
        mobods.push_back(SimTK::MobilizedBody::Universal(parent, X_PF, info, X_BM));
        break;
      case JointType::Ball: mobods.push_back(SimTK::MobilizedBody::Ball(parent, X_PF, info, X_BM)); break;
      case JointType::Free: mobods.push_back(SimTK::MobilizedBody::Free(parent, X_PF, info, X_BM)); break;
    }
  }
}
}  // namespace

Multibody::Multibody(const BodyDescription& body) : impl_(std::make_unique<Impl>()) {
  checkBodyDescription(body);
  Impl& m = *impl_;
  m.body = body;
  addSegments(body, m.matter, m.mobods);
  m.system.realizeTopology();
  m.default_state = m.system.getDefaultState();
  m.system.realizeModel(m.default_state);
  for (const SimTK::MobilizedBody& mb : m.mobods) {
    Coordinates c;
    c.q0 = mb.getFirstQIndex(m.default_state);
    c.nq = static_cast<std::size_t>(mb.getNumQ(m.default_state));
    c.u0 = mb.getFirstUIndex(m.default_state);
    c.nu = static_cast<std::size_t>(mb.getNumU(m.default_state));
    m.coords.push_back(c);
  }
  for (const Segment& seg : body.segments) {
    Impl::Frames f;
    const Eigen::Matrix3d R_MB = seg.X_BM.linear().transpose();
    const Eigen::Vector3d p_MB = -(R_MB * seg.X_BM.translation());
    for (int r = 0; r < 3; ++r) {
      for (int c = 0; c < 3; ++c) {
        f.R_PF[3 * r + c] = seg.X_PF.linear()(r, c);
        f.R_MB[3 * r + c] = R_MB(r, c);
      }
      f.p_PF[r] = seg.X_PF.translation()[r];
      f.p_MB[r] = p_MB[r];
    }
    m.frames.push_back(f);
  }
  m.nq = static_cast<std::size_t>(m.default_state.getNQ());
  m.nu = static_cast<std::size_t>(m.default_state.getNU());
}

Multibody::~Multibody() = default;

std::size_t Multibody::nq() const { return impl_->nq; }
std::size_t Multibody::nu() const { return impl_->nu; }
std::size_t Multibody::segments() const { return impl_->body.segments.size(); }
const BodyDescription& Multibody::description() const { return impl_->body; }

std::vector<std::string> Multibody::coordinateNames() const {
  std::vector<std::string> names(impl_->nq);
  for (std::size_t i = 0; i < impl_->mobods.size(); ++i) {
    const Segment& s = impl_->body.segments[i];
    const Coordinates& c = impl_->coords[i];
    static const char* pin[] = {"angle"};
    static const char* uni[] = {"angle_x", "angle_y"};
    static const char* ball[] = {"qw", "qx", "qy", "qz"};
    static const char* fre[] = {"qw", "qx", "qy", "qz", "px", "py", "pz"};
    const char** table = s.joint == JointType::Pin ? pin
                         : s.joint == JointType::Universal ? uni
                         : s.joint == JointType::Ball ? ball : fre;
    for (std::size_t k = 0; k < c.nq; ++k) names[c.q0 + k] = s.name + "." + table[k];
  }
  return names;
}

std::vector<std::string> Multibody::speedNames() const {
  std::vector<std::string> names(impl_->nu);
  for (std::size_t i = 0; i < impl_->mobods.size(); ++i) {
    const Segment& s = impl_->body.segments[i];
    const Coordinates& c = impl_->coords[i];
    static const char* pin[] = {"rate"};
    static const char* uni[] = {"rate_x", "rate_y"};
    static const char* ang[] = {"wx", "wy", "wz", "vx", "vy", "vz"};
    const char** table = s.joint == JointType::Pin ? pin : s.joint == JointType::Universal ? uni : ang;
    for (std::size_t k = 0; k < c.nu; ++k) names[c.u0 + k] = s.name + "." + table[k];
  }
  return names;
}

std::string Multibody::summary() const {
  int n[5] = {0, 0, 0, 0, 0};
  for (const Segment& s : impl_->body.segments) ++n[static_cast<int>(s.joint)];
  std::ostringstream os;
  os << segments() << " segments, " << nu() << " DOF (nq " << nq() << "); joints: " << n[1]
     << " pin, " << n[2] << " universal, " << n[3] << " ball, " << n[4] << " free, " << n[0]
     << " weld";
  // Joint springs: how many joints have one, and their stiffnesses' range.
  int sprung = 0;
  double k_lo = 0, k_hi = 0;
  for (const Segment& s : impl_->body.segments) {
    std::vector<double> ks;
    for (const JointSpring& sp : s.springs) ks.push_back(sp.stiffness);
    for (const BallSpring& sp : s.ball_springs) ks.push_back(sp.stiffness);
    if (ks.empty()) continue;
    const auto [lo, hi] = std::minmax_element(ks.begin(), ks.end());
    k_lo = sprung ? std::min(k_lo, *lo) : *lo;
    k_hi = sprung ? std::max(k_hi, *hi) : *hi;
    ++sprung;
  }
  if (sprung > 0) {
    os << "; springs on " << sprung << (sprung == 1 ? " joint" : " joints") << ", k " << k_lo;
    if (k_hi > k_lo) os << "-" << k_hi;
    os << " N·m/rad";
  }
  return os.str();
}

std::unique_ptr<Multibody::Scratch, void (*)(Multibody::Scratch*)> Multibody::makeScratch() const {
  auto* s = new Scratch;
  s->state = impl_->default_state;
  const int nb = impl_->matter.getNumBodies();
  s->mobility.resize(static_cast<int>(impl_->nu));
  s->body_forces.resize(nb);
  s->udot.resize(static_cast<int>(impl_->nu));
  s->A_GB.resize(nb);
  return {s, [](Scratch* p) { delete p; }};
}

void Multibody::stateScales(double* q, double* u) const {
  const Impl& m = *impl_;
  for (std::size_t i = 0; i < m.mobods.size(); ++i) {
    const Coordinates& c = m.coords[i];
    for (std::size_t k = 0; k < c.nq; ++k) q[c.q0 + k] = 1.0;
    for (std::size_t k = 0; k < c.nu; ++k) u[c.u0 + k] = 1.0;
    if (m.body.segments[i].joint == JointType::Free) {
      // Simbody's free mobilizer: q = (quaternion, translation), u = (angular, linear).
      for (std::size_t k = c.nq - 3; k < c.nq; ++k) q[c.q0 + k] = 0.01;
      for (std::size_t k = 3; k < c.nu; ++k) u[c.u0 + k] = 0.01;
    }
  }
}

void Multibody::initialState(double* q, double* u) const {
  const Impl& m = *impl_;
  SimTK::State st = m.default_state;
  for (std::size_t i = 0; i < m.mobods.size(); ++i) {
    const Segment& s = m.body.segments[i];
    const SimTK::MobilizedBody& mb = m.mobods[i];
    switch (s.joint) {
      case JointType::Weld: break;
      case JointType::Pin: mb.setOneQ(st, 0, s.initial_angles[0]); break;
      case JointType::Universal:
        mb.setOneQ(st, 0, s.initial_angles[0]);
        mb.setOneQ(st, 1, s.initial_angles[1]);
        break;
      case JointType::Ball:
      case JointType::Free: {
        const double angle = s.initial_rotation.norm();
        SimTK::Rotation R;  // identity
        if (angle > 0)
          R.setRotationFromAngleAboutUnitVector(angle, SimTK::UnitVec3(toSimTK(s.initial_rotation)));
        if (s.joint == JointType::Ball)
          mb.setQToFitRotation(st, R);
        else
          mb.setQToFitTransform(st, SimTK::Transform(R, toSimTK(s.initial_translation)));
        break;
      }
    }
    for (std::size_t k = 0; k < m.coords[i].nu; ++k)
      mb.setOneU(st, static_cast<int>(k), s.initial_speeds[static_cast<int>(k)]);
  }
  for (std::size_t i = 0; i < m.nq; ++i) q[i] = st.getQ()[static_cast<int>(i)];
  for (std::size_t i = 0; i < m.nu; ++i) u[i] = st.getU()[static_cast<int>(i)];
}

namespace {
// Segment poses of a state realized to Position.
void readPoses(const std::vector<SimTK::MobilizedBody>& mobods, const SimTK::State& state,
               BodyKinematics& kin) {
  for (std::size_t i = 0; i < mobods.size(); ++i) {
    const SimTK::Transform& X = mobods[i].getBodyTransform(state);
    double* R = &kin.R[9 * i];
    for (int r = 0; r < 3; ++r)
      for (int c = 0; c < 3; ++c) R[3 * r + c] = X.R().asMat33()(r, c);
    for (int k = 0; k < 3; ++k) kin.p[3 * i + k] = X.p()[k];
  }
}
}  // namespace

void Multibody::setPositions(Scratch& s, double /*t*/, const double* q, BodyKinematics& kin) const {
  const Impl& m = *impl_;
  // The scratch state's time is left alone: nothing in the tree depends on time (no prescribed
  // motion, no force elements), and setting it would invalidate Stage::Time, so that every
  // evaluation realized Time again (5 % of an RHS evaluation of the 5-segment chain, measured
  // with callgrind). Results are the same bit for bit.
  SimTK::Vector& Q = s.state.updQ();
  for (std::size_t i = 0; i < m.nq; ++i) Q[static_cast<int>(i)] = q[i];
  m.system.realize(s.state, SimTK::Stage::Position);
  readPoses(m.mobods, s.state, kin);
}

void Multibody::setVelocities(Scratch& s, const double* u, BodyKinematics& kin, double* qdot) const {
  const Impl& m = *impl_;
  SimTK::Vector& U = s.state.updU();
  for (std::size_t i = 0; i < m.nu; ++i) U[static_cast<int>(i)] = u[i];
  m.system.realize(s.state, SimTK::Stage::Velocity);
  for (std::size_t i = 0; i < m.mobods.size(); ++i) {
    const SimTK::SpatialVec& V = m.mobods[i].getBodyVelocity(s.state);
    for (int k = 0; k < 3; ++k) {
      kin.w[3 * i + k] = V[0][k];
      kin.v[3 * i + k] = V[1][k];
    }
  }
  const SimTK::Vector& QD = s.state.getQDot();
  for (std::size_t i = 0; i < m.nq; ++i) qdot[i] = QD[static_cast<int>(i)];
}

namespace {
// C = A·B for row-major 3×3; y = A·x.
inline void mul33(const double* A, const double* B, double* C) {
  for (int r = 0; r < 3; ++r)
    for (int c = 0; c < 3; ++c) C[3 * r + c] = A[3 * r] * B[c] + A[3 * r + 1] * B[3 + c] + A[3 * r + 2] * B[6 + c];
}
inline void mul3(const double* A, const double* x, double* y) {
  for (int r = 0; r < 3; ++r) y[r] = A[3 * r] * x[0] + A[3 * r + 1] * x[1] + A[3 * r + 2] * x[2];
}
inline void cross(const double* a, const double* b, double* c) {
  c[0] = a[1] * b[2] - a[2] * b[1];
  c[1] = a[2] * b[0] - a[0] * b[2];
  c[2] = a[0] * b[1] - a[1] * b[0];
}
// The rotation of a quaternion (w, x, y, z), normalised first as Simbody does.
inline void quaternionRotation(const double* q, double* R) {
  double n[4];
  unitQuaternion(q, n);
  const double w = n[0], x = n[1], y = n[2], z = n[3];
  R[0] = 1 - 2 * (y * y + z * z), R[1] = 2 * (x * y - w * z), R[2] = 2 * (x * z + w * y);
  R[3] = 2 * (x * y + w * z), R[4] = 1 - 2 * (x * x + z * z), R[5] = 2 * (y * z - w * x);
  R[6] = 2 * (x * z - w * y), R[7] = 2 * (y * z + w * x), R[8] = 1 - 2 * (x * x + y * y);
}
}  // namespace

// Down the tree in segment order (parents first): for segment B on parent P through F and M,
// R_F = R_P·R_PF, p_F = p_P + R_P·p_PF; R_M = R_F·R_FM(q), p_M = p_F + R_F·p_FM(q);
// R_B = R_M·R_MB, p_B = p_M + R_M·p_MB; ω_B = ω_P + R_F·ω_FM, and the origin's velocity
// v_B = v_P + ω_P×(p_B − p_P) + R_F·v_FM + (R_F·ω_FM)×(p_B − p_M). The joints' maps are
// Simbody's: pin about F's z (u = q̇), universal x then the new y (u = q̇), ball and free a
// quaternion (w, x, y, z) with u = ω_FM in F, free's translation and its u = v_FM in F.
void Multibody::forwardKinematics(const double* q, const double* u, BodyKinematics& kin) const {
  const Impl& m = *impl_;
  static const double kI[9] = {1, 0, 0, 0, 1, 0, 0, 0, 1};
  static const double kZero[3] = {0, 0, 0};
  for (std::size_t i = 0; i < m.frames.size(); ++i) {
    const Segment& seg = m.body.segments[i];
    const Impl::Frames& f = m.frames[i];
    const Coordinates& c = m.coords[i];
    const bool ground = seg.parent < 0;
    const std::size_t pi = ground ? 0 : static_cast<std::size_t>(seg.parent);
    const double* R_P = ground ? kI : &kin.R[9 * pi];
    const double* p_P = ground ? kZero : &kin.p[3 * pi];
    const double* w_P = ground ? kZero : &kin.w[3 * pi];
    const double* v_P = ground ? kZero : &kin.v[3 * pi];
    // The joint: R_FM, p_FM, ω_FM and v_FM (in F).
    double R_FM[9] = {1, 0, 0, 0, 1, 0, 0, 0, 1}, p_FM[3] = {0, 0, 0}, w_FM[3] = {0, 0, 0}, v_FM[3] = {0, 0, 0};
    const double* qj = q + c.q0;
    const double* uj = u + c.u0;
    switch (seg.joint) {
      case JointType::Weld: break;
      case JointType::Pin: {
        const double s = std::sin(qj[0]), co = std::cos(qj[0]);
        R_FM[0] = co, R_FM[1] = -s, R_FM[3] = s, R_FM[4] = co;
        w_FM[2] = uj[0];
        break;
      }
      case JointType::Universal: {
        const double s0 = std::sin(qj[0]), c0 = std::cos(qj[0]), s1 = std::sin(qj[1]), c1 = std::cos(qj[1]);
        // Rx(q0)·Ry(q1)
        R_FM[0] = c1, R_FM[1] = 0, R_FM[2] = s1;
        R_FM[3] = s0 * s1, R_FM[4] = c0, R_FM[5] = -s0 * c1;
        R_FM[6] = -c0 * s1, R_FM[7] = s0, R_FM[8] = c0 * c1;
        // ω = u0·x + u1·(Rx(q0)·y)
        w_FM[0] = uj[0], w_FM[1] = uj[1] * c0, w_FM[2] = uj[1] * s0;
        break;
      }
      case JointType::Ball:
        quaternionRotation(qj, R_FM);
        for (int k = 0; k < 3; ++k) w_FM[k] = uj[k];
        break;
      case JointType::Free:
        quaternionRotation(qj, R_FM);
        for (int k = 0; k < 3; ++k) {
          p_FM[k] = qj[4 + k];
          w_FM[k] = uj[k];
          v_FM[k] = uj[3 + k];
        }
        break;
    }
    double R_F[9], p_F[3], R_M[9], p_M[3], x[3];
    mul33(R_P, f.R_PF, R_F);
    mul3(R_P, f.p_PF, x);
    for (int k = 0; k < 3; ++k) p_F[k] = p_P[k] + x[k];
    mul33(R_F, R_FM, R_M);
    mul3(R_F, p_FM, x);
    for (int k = 0; k < 3; ++k) p_M[k] = p_F[k] + x[k];
    double* R_B = &kin.R[9 * i];
    double* p_B = &kin.p[3 * i];
    mul33(R_M, f.R_MB, R_B);
    mul3(R_M, f.p_MB, x);
    for (int k = 0; k < 3; ++k) p_B[k] = p_M[k] + x[k];
    double w_G[3], v_G[3], r_P[3], r_M[3], a[3], b[3];
    mul3(R_F, w_FM, w_G);
    mul3(R_F, v_FM, v_G);
    for (int k = 0; k < 3; ++k) {
      r_P[k] = p_B[k] - p_P[k];
      r_M[k] = p_B[k] - p_M[k];
    }
    cross(w_P, r_P, a);
    cross(w_G, r_M, b);
    for (int k = 0; k < 3; ++k) {
      kin.w[3 * i + k] = w_P[k] + w_G[k];
      kin.v[3 * i + k] = v_P[k] + a[k] + v_G[k] + b[k];
    }
  }
}

void Multibody::gravityForces(const BodyKinematics& kin, ForceBuffer& out) const {
  const Impl& m = *impl_;
  const Eigen::Vector3d& g = m.body.gravity;
  if (g.squaredNorm() == 0) return;
  for (std::size_t i = 0; i < m.mobods.size(); ++i) {
    const Segment& seg = m.body.segments[i];
    const Eigen::Vector3d r = kin.R_WB(i) * seg.com;  // origin -> centre of mass, in ground
    const Eigen::Vector3d f = seg.mass * g;
    const Eigen::Vector3d t = r.cross(f);
    double* b = &out.body[6 * i];
    for (int k = 0; k < 3; ++k) {
      b[k] += t[k];
      b[3 + k] += f[k];
    }
  }
}

double Multibody::gravityPotential(const BodyKinematics& kin) const {
  const Impl& m = *impl_;
  double pe = 0;
  for (std::size_t i = 0; i < m.mobods.size(); ++i) {
    const Segment& seg = m.body.segments[i];
    const Eigen::Vector3d p = kin.p_WB(i) + kin.R_WB(i) * seg.com;
    pe -= seg.mass * m.body.gravity.dot(p);
  }
  return pe;
}

// Joint limits as generalized forces. For pin and universal joints the coordinates are the
// angles; for a ball joint the generalized force conjugate to u = w_FM (in F) is a torque in
// F, and each limit pushes along the gradient of its angle, so the elastic part is exactly
// the gradient of the potential k·δ³/3.
void Multibody::limitForces(const double* q, const double* u, ForceBuffer& out) const {
  const Impl& m = *impl_;
  for (std::size_t i = 0; i < m.mobods.size(); ++i) {
    const Segment& seg = m.body.segments[i];
    const JointLimits& L = seg.limits;
    if (!L.enabled) continue;
    const Coordinates& c = m.coords[i];
    if (seg.joint == JointType::Pin || seg.joint == JointType::Universal) {
      for (std::size_t k = 0; k < c.nq; ++k) {
        const int j = static_cast<int>(k);
        out.mobility[c.u0 + k] += rangeLimitForce(L, q[c.q0 + k], L.lower[j], L.upper[j], u[c.u0 + k]);
      }
    } else if (seg.joint == JointType::Ball && L.euler) {
      double qn[4], ang[3], G[3][3];
      unitQuaternion(q + c.q0, qn);
      eulerXyz(qn, ang, G);
      const double* w = u + c.u0;
      for (int a = 0; a < 3; ++a) {
        const double rate = G[a][0] * w[0] + G[a][1] * w[1] + G[a][2] * w[2];
        const double f = rangeLimitForce(L, ang[a], L.euler_lower[a], L.euler_upper[a], rate);
        for (int k = 0; k < 3; ++k) out.mobility[c.u0 + k] += f * G[a][k];
      }
    } else if (seg.joint == JointType::Ball && L.elliptic_swing) {
      double qn[4], qa[4], ga[3], g[3];
      unitQuaternion(q + c.q0, qn);
      toAxisFrame(qn, L.twist_axis, qa);
      const double* w = u + c.u0;
      const double delta = ellipticSwingDepth(qa, L.swing_lower, L.swing_upper, ga);
      if (delta > 0) {
        fromAxisFrame(ga, L.twist_axis, g);
        const double rate = g[0] * w[0] + g[1] * w[1] + g[2] * w[2];
        const double f = limitMagnitude(L.stiffness, L.damping, delta, rate);
        for (int k = 0; k < 3; ++k) out.mobility[c.u0 + k] -= f * g[k];
      }
      double psi;
      if (twistAngle(qa, &psi, ga)) {
        fromAxisFrame(ga, L.twist_axis, g);
        const double rate = g[0] * w[0] + g[1] * w[1] + g[2] * w[2];
        const double f = rangeLimitForce(L, psi, L.min_twist, L.max_twist, rate);
        for (int k = 0; k < 3; ++k) out.mobility[c.u0 + k] += f * g[k];
      }
    } else if (seg.joint == JointType::Ball) {
      double qn[4];
      unitQuaternion(q + c.q0, qn);
      const double* w = u + c.u0;
      double g[3];
      const double phi = swingAngle(qn, g);
      if (phi > L.max_swing) {
        const double rate = g[0] * w[0] + g[1] * w[1] + g[2] * w[2];
        const double f = limitMagnitude(L.stiffness, L.damping, phi - L.max_swing, rate);
        for (int k = 0; k < 3; ++k) out.mobility[c.u0 + k] -= f * g[k];
      }
      double psi;
      if (twistAngle(qn, &psi, g)) {
        const double rate = g[0] * w[0] + g[1] * w[1] + g[2] * w[2];
        const double f = rangeLimitForce(L, psi, L.min_twist, L.max_twist, rate);
        for (int k = 0; k < 3; ++k) out.mobility[c.u0 + k] += f * g[k];
      }
    }
  }
}

double Multibody::limitPotential(const double* q) const {
  const Impl& m = *impl_;
  auto cube = [](double d, double k) { return k * d * d * d / 3.0; };
  double pe = 0;
  for (std::size_t i = 0; i < m.mobods.size(); ++i) {
    const Segment& seg = m.body.segments[i];
    const JointLimits& L = seg.limits;
    if (!L.enabled) continue;
    const Coordinates& c = m.coords[i];
    if (seg.joint == JointType::Pin || seg.joint == JointType::Universal) {
      for (std::size_t k = 0; k < c.nq; ++k) {
        const double a = q[c.q0 + k];
        pe += rangeLimitPotential(L, a, L.lower[static_cast<int>(k)], L.upper[static_cast<int>(k)]);
      }
    } else if (seg.joint == JointType::Ball && L.euler) {
      double qn[4], ang[3], G[3][3];
      unitQuaternion(q + c.q0, qn);
      eulerXyz(qn, ang, G);
      for (int a = 0; a < 3; ++a) {
        pe += rangeLimitPotential(L, ang[a], L.euler_lower[a], L.euler_upper[a]);
      }
    } else if (seg.joint == JointType::Ball && L.elliptic_swing) {
      double qn[4], qa[4], g[3], psi;
      unitQuaternion(q + c.q0, qn);
      toAxisFrame(qn, L.twist_axis, qa);
      const double delta = ellipticSwingDepth(qa, L.swing_lower, L.swing_upper, g);
      if (delta > 0) pe += cube(delta, L.stiffness);
      if (twistAngle(qa, &psi, g)) {
        pe += rangeLimitPotential(L, psi, L.min_twist, L.max_twist);
      }
    } else if (seg.joint == JointType::Ball) {
      double qn[4], g[3], psi;
      unitQuaternion(q + c.q0, qn);
      const double phi = swingAngle(qn, g);
      if (phi > L.max_swing) pe += cube(phi - L.max_swing, L.stiffness);
      if (twistAngle(qn, &psi, g)) {
        pe += rangeLimitPotential(L, psi, L.min_twist, L.max_twist);
      }
    }
  }
  return pe;
}

void Multibody::springForces(const double* q, const double* u, ForceBuffer& out) const {
  const Impl& m = *impl_;
  for (std::size_t i = 0; i < m.mobods.size(); ++i) {
    const Coordinates& c = m.coords[i];
    for (const JointSpring& sp : m.body.segments[i].springs) {
      const std::size_t k = static_cast<std::size_t>(sp.coordinate);
      out.mobility[c.u0 + k] -= sp.stiffness * (q[c.q0 + k] - sp.rest) + sp.damping * u[c.u0 + k];
    }
    for (const BallSpring& sp : m.body.segments[i].ball_springs) {
      const Eigen::Vector3d tau = sp.stiffness * (sp.rest * ballSpringRotation(q + c.q0, sp.rest));
      for (std::size_t k = 0; k < 3; ++k) out.mobility[c.u0 + k] -= tau[static_cast<int>(k)] + sp.damping * u[c.u0 + k];
    }
  }
}

double Multibody::springPotential(const double* q) const {
  const Impl& m = *impl_;
  double pe = 0;
  for (std::size_t i = 0; i < m.mobods.size(); ++i)
    for (const JointSpring& sp : m.body.segments[i].springs) {
      const double d = q[m.coords[i].q0 + static_cast<std::size_t>(sp.coordinate)] - sp.rest;
      pe += 0.5 * sp.stiffness * d * d;
    }
  for (std::size_t i = 0; i < m.mobods.size(); ++i)
    for (const BallSpring& sp : m.body.segments[i].ball_springs)
      pe += 0.5 * sp.stiffness * ballSpringRotation(q + m.coords[i].q0, sp.rest).squaredNorm();
  return pe;
}

void Multibody::accelerations(Scratch& s, const ForceBuffer& total, double* udot) const {
  const Impl& m = *impl_;
  for (std::size_t i = 0; i < m.nu; ++i) s.mobility[static_cast<int>(i)] = total.mobility[i];
  s.body_forces[0] = SimTK::SpatialVec(SimTK::Vec3(0), SimTK::Vec3(0));  // ground
  for (std::size_t i = 0; i < m.mobods.size(); ++i) {
    const double* b = &total.body[6 * i];
    s.body_forces[static_cast<int>(i + 1)] =
        SimTK::SpatialVec(SimTK::Vec3(b[0], b[1], b[2]), SimTK::Vec3(b[3], b[4], b[5]));
  }
  m.system.realize(s.state, SimTK::Stage::Dynamics);
  m.matter.calcAccelerationIgnoringConstraints(s.state, s.mobility, s.body_forces, s.udot, s.A_GB);
  for (std::size_t i = 0; i < m.nu; ++i) udot[i] = s.udot[static_cast<int>(i)];
}

void Multibody::bodyAccelerations(Scratch& s, const double* udot, double* A) const {
  const Impl& m = *impl_;
  for (std::size_t i = 0; i < m.nu; ++i) s.udot[static_cast<int>(i)] = udot[i];
  m.matter.calcBodyAccelerationFromUDot(s.state, s.udot, s.A_GB);
  for (std::size_t i = 0; i < m.mobods.size(); ++i) {
    const SimTK::SpatialVec& a = s.A_GB[static_cast<int>(i + 1)];
    for (int k = 0; k < 3; ++k) {
      A[6 * i + k] = a[0][k];
      A[6 * i + 3 + k] = a[1][k];
    }
  }
}

double Multibody::kineticEnergy(const Scratch& s) const {
  return impl_->matter.calcKineticEnergy(s.state);
}

void Multibody::multiplyByN(Scratch& s, double t, const double* q, const double* u, double* qdot) const {
  const Impl& m = *impl_;
  s.state.setTime(t);
  SimTK::Vector& Q = s.state.updQ();
  for (std::size_t i = 0; i < m.nq; ++i) Q[static_cast<int>(i)] = q[i];
  m.system.realize(s.state, SimTK::Stage::Position);
  s.u_in.resize(static_cast<int>(m.nu));
  for (std::size_t i = 0; i < m.nu; ++i) s.u_in[static_cast<int>(i)] = u[i];
  s.qdot_out.resize(static_cast<int>(m.nq));
  m.matter.multiplyByN(s.state, false, s.u_in, s.qdot_out);
  for (std::size_t i = 0; i < m.nq; ++i) qdot[i] = s.qdot_out[static_cast<int>(i)];
}

void Multibody::normalizeQuaternions(double* q) const {
  const Impl& m = *impl_;
  for (std::size_t i = 0; i < m.mobods.size(); ++i) {
    const JointType j = m.body.segments[i].joint;
    if (j != JointType::Ball && j != JointType::Free) continue;
    double* qq = q + m.coords[i].q0;
    const double n = std::sqrt(qq[0] * qq[0] + qq[1] * qq[1] + qq[2] * qq[2] + qq[3] * qq[3]);
    for (int k = 0; k < 4; ++k) qq[k] /= n;
  }
}

void IntrinsicForceImpl::calcForce(const SimTK::State& state,
                                   SimTK::Vector_<SimTK::SpatialVec>& bodyForces,
                                   SimTK::Vector_<SimTK::Vec3>&,
                                   SimTK::Vector& mobilityForces) const {
  const std::size_t nu = mb_.nu(), nb = mb_.segments();
  ForceBuffer buf("intrinsic", nu, nb);
  BodyKinematics kin;
  kin.resize(nb);
  readPoses(mobods_, state, kin);
  mb_.gravityForces(kin, buf);
  mb_.limitForces(&state.getQ()[0], &state.getU()[0], buf);
  mb_.springForces(&state.getQ()[0], &state.getU()[0], buf);
  for (std::size_t i = 0; i < nu; ++i) mobilityForces[static_cast<int>(i)] += buf.mobility[i];
  for (std::size_t i = 0; i < nb; ++i) {
    const double* b = &buf.body[6 * i];
    bodyForces[static_cast<int>(i + 1)] +=
        SimTK::SpatialVec(SimTK::Vec3(b[0], b[1], b[2]), SimTK::Vec3(b[3], b[4], b[5]));
  }
}

SimTK::Real IntrinsicForceImpl::calcPotentialEnergy(const SimTK::State& state) const {
  BodyKinematics kin;
  kin.resize(mb_.segments());
  readPoses(mobods_, state, kin);
  return mb_.gravityPotential(kin) + mb_.limitPotential(&state.getQ()[0]) +
         mb_.springPotential(&state.getQ()[0]);
}

std::vector<double> Multibody::integrateWithCPodes(double t_end, double rtol) const {
  const Impl& m = *impl_;
  std::vector<double> q(m.nq), u(m.nu);
  initialState(q.data(), u.data());
  // The same tree in a system of its own, with the intrinsic forces as a force element (same
  // segment order, so the same q and u layout as the engine's system).
  SimTK::MultibodySystem system;
  SimTK::SimbodyMatterSubsystem matter(system);
  SimTK::GeneralForceSubsystem forces(system);
  std::vector<SimTK::MobilizedBody> mobods;
  addSegments(m.body, matter, mobods);
  SimTK::Force::Custom intrinsic(forces, new IntrinsicForceImpl(*this, mobods));
  system.realizeTopology();
  SimTK::State st = system.getDefaultState();
  system.realizeModel(st);
  for (std::size_t i = 0; i < m.nq; ++i) st.updQ()[static_cast<int>(i)] = q[i];
  for (std::size_t i = 0; i < m.nu; ++i) st.updU()[static_cast<int>(i)] = u[i];
  SimTK::CPodesIntegrator integ(system, SimTK::CPodes::BDF);
  integ.setAccuracy(rtol);
  integ.setProjectEveryStep(false);
  integ.setInternalStepLimit(1000000);
  SimTK::TimeStepper ts(system, integ);
  ts.initialize(st);
  ts.stepTo(t_end);
  const SimTK::State& out = integ.getState();
  std::vector<double> result(m.nq);
  for (std::size_t i = 0; i < m.nq; ++i) result[i] = out.getQ()[static_cast<int>(i)];
  return result;
}

}  // namespace fetalsim::dynamics
