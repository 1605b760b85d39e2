#pragma once
// Body description: the plain-data input of the Simbody tree builder. Segments are listed
// parents first; each hangs on its parent (or on ground) through one joint.
//
// Joint frames follow Simbody's convention: F is fixed on the parent (pose X_PF in the parent
// frame), M is fixed on the segment (pose X_BM in the segment frame); the joint moves M
// relative to F.
//   pin:       one rotation about F's z axis (q = angle, u = rate)
//   universal: rotation about F's x, then about the new y (q = two angles, u = their rates)
//   ball:      any rotation; q = quaternion (w, x, y, z), u = angular velocity w_FM in F
//   weld:      no motion
//   free:      ball + translation (q = quaternion, position; u = w_FM, v_FM, both in F)

#include <string>
#include <vector>

#include <Eigen/Core>
#include <Eigen/Geometry>

namespace fetalsim::dynamics {

enum class JointType { Weld, Pin, Universal, Ball, Free };

/// Smooth stiff limits. Outside a range by δ (rad) the restoring generalized force is
/// k·δ² + c·δ·δ̇ (zero and with zero slope at the limit: C¹, so CVODE's error control sees no
/// kink; the damping part never pulls). Potential k·δ³/3.
struct JointLimits {
  bool enabled = false;
  /// pin: [lower[0], upper[0]]; universal: both coordinates.
  Eigen::Vector2d lower = Eigen::Vector2d::Zero();
  Eigen::Vector2d upper = Eigen::Vector2d::Zero();
  /// ball: swing cone (angle between F's and M's z axes) and twist about z (swing-twist
  /// decomposition), radians.
  double max_swing = 0;
  double min_twist = 0, max_twist = 0;
  /// ball, swing-twist about the axis twist_axis of F (0 x, 1 y, 2 z; the twist limits are
  /// min_twist, max_twist about it) with a swing limit that depends on the swing's direction:
  /// the swing rotation φ·n (n ⊥ the twist axis) is limited by the ellipse through the four
  /// bounds swing_lower[i] < 0 < swing_upper[i] about the axes (twist_axis + 1 + i) mod 3, each
  /// quadrant its own quarter ellipse (C¹ where they meet). Outside it, δ = φ − φ_lim(n), the
  /// angle beyond the limit along the swing's own direction. Used when elliptic_swing is set
  /// (max_swing is then ignored); regular over the whole range up to a swing of π.
  bool elliptic_swing = false;
  int twist_axis = 2;
  Eigen::Vector2d swing_lower = Eigen::Vector2d::Zero();
  Eigen::Vector2d swing_upper = Eigen::Vector2d::Zero();
  /// ball, instead of swing and twist: independent limits on the x-y-z Euler angles (a, b, c)
  /// of the joint's rotation R_FM = Rx(a)·Ry(b)·Rz(c), radians; b must stay within (-π/2, π/2),
  /// where the angles are defined.
  bool euler = false;
  Eigen::Vector3d euler_lower = Eigen::Vector3d::Zero();
  Eigen::Vector3d euler_upper = Eigen::Vector3d::Zero();
  double stiffness = 0;  ///< k, N·m/rad²
  double damping = 0;    ///< c, N·m·s/rad²
};

/// A linear spring-damper on one joint coordinate (pin or universal): f = -k(q - q_rest) - c·u.
struct JointSpring {
  int coordinate = 0;
  double stiffness = 0;
  double rest = 0;
  double damping = 0;
};

/// A rotational spring-damper on a ball joint: τ = −k·R₀·φ − c·u (in F, conjugate to the
/// ball's u, the angular velocity of M in F), where R₀ is the rest rotation and φ the rotation
/// vector of R₀ᵀ·R_FM (|φ| ≤ π); potential ½k|φ|². About a fixed axis through the rest it is a
/// linear torsion spring at any angle.
struct BallSpring {
  double stiffness = 0;  ///< k, N·m/rad
  double damping = 0;    ///< c, N·m·s/rad
  Eigen::Quaterniond rest = Eigen::Quaterniond::Identity();  ///< R₀ (of M in F)
};

struct Segment {
  std::string name;
  int parent = -1;  ///< index of an earlier segment, -1 for ground
  double mass = 1.0;
  Eigen::Vector3d com = Eigen::Vector3d::Zero();         ///< centre of mass in the segment frame
  Eigen::Matrix3d inertia = Eigen::Matrix3d::Identity();  ///< about the centre of mass, segment axes
  JointType joint = JointType::Pin;
  Eigen::Isometry3d X_PF = Eigen::Isometry3d::Identity();
  Eigen::Isometry3d X_BM = Eigen::Isometry3d::Identity();
  JointLimits limits;
  std::vector<JointSpring> springs;
  std::vector<BallSpring> ball_springs;  ///< ball joints: at most one
  /// Initial joint position: pin/universal angles; ball/free rotation as a rotation vector
  /// (axis·angle, in F); free also a translation.
  Eigen::Vector3d initial_rotation = Eigen::Vector3d::Zero();
  Eigen::Vector3d initial_translation = Eigen::Vector3d::Zero();
  Eigen::Vector2d initial_angles = Eigen::Vector2d::Zero();
  /// Initial generalized speeds (first nu entries used).
  Eigen::Matrix<double, 6, 1> initial_speeds = Eigen::Matrix<double, 6, 1>::Zero();
};

struct BodyDescription {
  std::vector<Segment> segments;
  Eigen::Vector3d gravity = Eigen::Vector3d::Zero();  ///< m/s², in ground
};

/// Each segment's pose in ground with every joint at zero (q = 0: X_FM the identity), from
/// the joint frames alone (no Simbody): X_GB = X_GP · X_PF · X_BM⁻¹.
std::vector<Eigen::Isometry3d> zeroPosePoses(const BodyDescription& body);

/// Throws std::invalid_argument naming the segment and the field when the description is not
/// a valid tree (parent order, positive mass, positive-definite inertia, limit ranges).
void checkBodyDescription(const BodyDescription& body);

}  // namespace fetalsim::dynamics
