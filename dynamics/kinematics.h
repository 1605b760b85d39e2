#pragma once
// Segment kinematics in plain arrays, filled by the multibody stage of the RHS and read by the
// leaf modules (as Eigen maps): per segment, the rotation R_WB (row-major 3×3), the origin
// p_WB, the angular velocity w_WB and the origin's velocity v_WB, all in ground.

#include <cstddef>
#include <vector>

#include <Eigen/Core>
#include <Eigen/Geometry>

namespace fetalsim::dynamics {

struct BodyKinematics {
  std::vector<double> R;  // 9 per segment
  std::vector<double> p;  // 3 per segment
  std::vector<double> w;  // 3 per segment
  std::vector<double> v;  // 3 per segment

  void resize(std::size_t segments) {
    R.assign(9 * segments, 0.0);
    p.assign(3 * segments, 0.0);
    w.assign(3 * segments, 0.0);
    v.assign(3 * segments, 0.0);
  }
  std::size_t segments() const { return p.size() / 3; }
  const double* origin(std::size_t seg) const { return &p[3 * seg]; }

  using Mat3Map = Eigen::Map<const Eigen::Matrix<double, 3, 3, Eigen::RowMajor>>;
  using Vec3Map = Eigen::Map<const Eigen::Vector3d>;
  Mat3Map R_WB(std::size_t seg) const { return Mat3Map(&R[9 * seg]); }
  Vec3Map p_WB(std::size_t seg) const { return Vec3Map(&p[3 * seg]); }
  Vec3Map w_WB(std::size_t seg) const { return Vec3Map(&w[3 * seg]); }
  Vec3Map v_WB(std::size_t seg) const { return Vec3Map(&v[3 * seg]); }
  /// Velocity of a point fixed on the segment, at p_W (ground).
  Eigen::Vector3d pointVelocity(std::size_t seg, const Eigen::Vector3d& p_W) const {
    return v_WB(seg) + w_WB(seg).cross(p_W - p_WB(seg));
  }
};

}  // namespace fetalsim::dynamics
