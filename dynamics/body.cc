#include "dynamics/body.h"

#include <cmath>
#include <stdexcept>

#include <Eigen/Eigenvalues>

namespace fetalsim::dynamics {

void checkBodyDescription(const BodyDescription& body) {
  if (body.segments.empty()) throw std::invalid_argument("body: no segments");
  for (std::size_t i = 0; i < body.segments.size(); ++i) {
    const Segment& s = body.segments[i];
    const std::string where = "body segment '" + s.name + "'";
    if (s.parent < -1 || s.parent >= static_cast<int>(i))
      throw std::invalid_argument(where + ": parent must be an earlier segment or ground (-1)");
    if (!(s.mass > 0) || !std::isfinite(s.mass))
      throw std::invalid_argument(where + ": mass must be positive");
    Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> es(s.inertia);
    if (!(es.eigenvalues().minCoeff() >= 0) || !s.inertia.isApprox(s.inertia.transpose()))
      throw std::invalid_argument(where + ": inertia must be symmetric positive semi-definite");
    const JointLimits& L = s.limits;
    if (L.enabled) {
      if (L.stiffness <= 0 || L.damping < 0)
        throw std::invalid_argument(where + ": limit stiffness must be > 0 and damping >= 0");
      if (s.joint == JointType::Pin || s.joint == JointType::Universal) {
        const int n = s.joint == JointType::Pin ? 1 : 2;
        for (int c = 0; c < n; ++c)
          if (!(L.lower[c] < L.upper[c]))
            throw std::invalid_argument(where + ": limit lower must be below upper");
      } else if (s.joint == JointType::Ball && L.euler) {
        for (int c = 0; c < 3; ++c)
          if (!(L.euler_lower[c] < L.euler_upper[c]))
            throw std::invalid_argument(where + ": Euler-angle limit lower must be below upper");
        if (!(L.euler_lower[1] > -M_PI / 2 && L.euler_upper[1] < M_PI / 2))
          throw std::invalid_argument(where + ": the middle Euler-angle limits must lie within (-pi/2, pi/2)");
      } else if (s.joint == JointType::Ball && L.elliptic_swing) {
        if (L.twist_axis < 0 || L.twist_axis > 2)
          throw std::invalid_argument(where + ": the twist axis must be 0 (x), 1 (y) or 2 (z)");
        for (int c = 0; c < 2; ++c)
          if (!(L.swing_lower[c] >= -M_PI && L.swing_lower[c] < 0 && L.swing_upper[c] > 0 && L.swing_upper[c] <= M_PI))
            throw std::invalid_argument(where + ": swing limits need -pi <= lower < 0 < upper <= pi");
        if (!(L.min_twist < L.max_twist))
          throw std::invalid_argument(where + ": ball limits need min_twist < max_twist");
      } else if (s.joint == JointType::Ball) {
        if (!(L.max_swing > 0 && L.max_swing <= M_PI) || !(L.min_twist < L.max_twist))
          throw std::invalid_argument(where + ": ball limits need 0 < max_swing <= pi and "
                                              "min_twist < max_twist");
      } else {
        throw std::invalid_argument(where + ": limits apply to pin, universal and ball joints");
      }
    }
    for (const JointSpring& sp : s.springs) {
      const int n = s.joint == JointType::Pin ? 1 : s.joint == JointType::Universal ? 2 : 0;
      if (sp.coordinate < 0 || sp.coordinate >= n)
        throw std::invalid_argument(where + ": spring coordinate out of range (pin and universal "
                                            "joints only)");
    }
    if (!s.ball_springs.empty() && (s.joint != JointType::Ball || s.ball_springs.size() > 1))
      throw std::invalid_argument(where + ": a rotational spring is for a ball joint, one per joint");
    for (const BallSpring& sp : s.ball_springs)
      if (!(sp.stiffness >= 0) || !(sp.damping >= 0) || !(std::abs(sp.rest.norm() - 1) < 1e-9))
        throw std::invalid_argument(where + ": a ball spring needs stiffness >= 0, damping >= 0 and a unit rest quaternion");
  }
}

std::vector<Eigen::Isometry3d> zeroPosePoses(const BodyDescription& body) {
  std::vector<Eigen::Isometry3d> X(body.segments.size(), Eigen::Isometry3d::Identity());
  for (std::size_t i = 0; i < body.segments.size(); ++i) {
    const Segment& s = body.segments[i];
    const Eigen::Isometry3d parent = s.parent < 0 ? Eigen::Isometry3d::Identity() : X[static_cast<std::size_t>(s.parent)];
    X[i] = parent * s.X_PF * s.X_BM.inverse();
  }
  return X;
}

}  // namespace fetalsim::dynamics
