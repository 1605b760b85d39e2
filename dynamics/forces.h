#pragma once
// Force buffers: what one force source applies to the body during an RHS evaluation, in
// plain arrays. mobility[nu] are generalized forces conjugate to u; body[6·segments] are,
// per segment, a torque about the segment's origin and a force, both in ground:
// (tx, ty, tz, fx, fy, fz). Each source writes its own buffer, so a validation case can
// attribute forces; the pipeline sums them before the acceleration stage.

#include <cstddef>
#include <string>
#include <vector>

#include "dynamics/kinematics.h"

namespace fetalsim::dynamics {

struct ForceBuffer {
  std::string source;
  std::vector<double> mobility;
  std::vector<double> body;

  ForceBuffer() = default;
  ForceBuffer(std::string name, std::size_t nu, std::size_t segments)
      : source(std::move(name)), mobility(nu, 0.0), body(6 * segments, 0.0) {}
  void clear() {
    std::fill(mobility.begin(), mobility.end(), 0.0);
    std::fill(body.begin(), body.end(), 0.0);
  }
  /// Force f_W (ground) applied at the point p_W (ground) of segment `seg`.
  void addForceAtPoint(const BodyKinematics& kin, std::size_t seg, const double* p_W,
                       const double* f_W) {
    const double* o = kin.origin(seg);
    const double r[3] = {p_W[0] - o[0], p_W[1] - o[1], p_W[2] - o[2]};
    double* b = &body[6 * seg];
    b[0] += r[1] * f_W[2] - r[2] * f_W[1];
    b[1] += r[2] * f_W[0] - r[0] * f_W[2];
    b[2] += r[0] * f_W[1] - r[1] * f_W[0];
    b[3] += f_W[0];
    b[4] += f_W[1];
    b[5] += f_W[2];
  }
};

}  // namespace fetalsim::dynamics
