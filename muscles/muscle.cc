#include "muscles/muscle.h"

#include <algorithm>
#include <cmath>

namespace fetalsim::muscles {

double forceLength(double l) {
  // KS06 appendix (He et al. 2001).
  const double r = std::abs(std::pow(std::max(l, 0.0), 2.8286) - 1.0) / 0.6182;
  return std::exp(-std::pow(r, 2.3680));
}

double forceVelocity(double v) {
  if (v >= 0) return (1.0 + 7.3125 * v) / (1.0 + 4.0625 * v);
  if (v < -1.0) return 0.0;  // shortening faster than Vmax: no active force (CHOICE)
  return (1.0 + v) / (1.0 - 2.25 * v);
}

double passiveForce(double l) {
  const double x = 0.05 * l;
  if (x <= 0.036) return 0.0;
  if (x < 0.057) return 0.1663 * (std::exp(208.2 * (x - 0.036)) - 1.0);
  return 13.0076 + 2743.0 * (x - 0.057);
}

double passiveDamping(double l) {
  const double x = 0.05 * l;
  if (x < 0.057) return 0.34624 * std::exp(208.2 * (x - 0.036));
  return 27.4;
}

double muscleForce(const MuscleParams& p, double a, double l, double v) {
  const double active = a * forceLength(l) * forceVelocity(v);
  const double passive = (passiveForce(l) + passiveDamping(l) * v) / 100.0;
  return std::max(0.0, p.f_max * (active + passive));
}

}  // namespace fetalsim::muscles
