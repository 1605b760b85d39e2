#include "muscles/spindle.h"

#include <algorithm>
#include <cmath>

namespace fetalsim::muscles {

double spindleFls(double ls) { return ls < 0.0025 ? 0.0009197 * std::exp(400.0 * ls) : ls; }

double intrafusalVelocity(const SpindleParams& p, double x, double y, double fusimotor) {
  const double z = x - y;
  const double ls = y - 0.035;  // = x − z − 0.035
  const double fvs = std::clamp(spindleB(fusimotor) * z / spindleFls(ls), 0.0, p.fvs_max);
  if (fvs > 1.0) return (1.0 - fvs) / (22.7 * fvs - 85.5);
  return (1.0 - fvs) / (-62.8 * fvs - 1.0);
}

double spindleRestingZ(double x, double fusimotor) {
  const double b = spindleB(fusimotor);
  // g(z) = b·z − fls(x − z − 0.035) increases with z: bisection on [0, x].
  double lo = 0.0, hi = x;
  for (int i = 0; i < 200 && hi - lo > 1e-16; ++i) {
    const double m = 0.5 * (lo + hi);
    if (b * m - spindleFls(x - m - 0.035) > 0) hi = m; else lo = m;
  }
  return 0.5 * (lo + hi);
}

void iaFilterDot(const SpindleParams& p, double z, const double* xf, double* xf_dot) {
  const double y1 = leadLagOutput(p.s1, z, xf[0]);
  const double y2 = leadLagOutput(p.s2, y1, xf[1]);
  xf_dot[0] = leadLagStateDot(p.s1, z, xf[0]);
  xf_dot[1] = leadLagStateDot(p.s2, y1, xf[1]);
  xf_dot[2] = p.low_pass * (y2 - xf[2]);
}

}  // namespace fetalsim::muscles
