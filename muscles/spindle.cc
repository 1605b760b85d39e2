#include "muscles/spindle.h"

#include <algorithm>
#include <cmath>

namespace fetalsim::muscles {

double spindleFls(double ls) { return ls < 0.0025 ? 0.0009197 * std::exp(400.0 * ls) : ls; }

double intrafusalVelocity(const SpindleParams& p, double x, double y, double fusimotor, double* dfdy) {
  const double z = x - y;
  const double ls = y - 0.035;
  const double b = spindleB(fusimotor);
  const double fls = spindleFls(ls), dfls = ls < 0.0025 ? 400.0 * fls : 1.0;
  const double raw = b * z / fls;
  const double fvs = std::clamp(raw, 0.0, p.fvs_max);
  // ∂fvs/∂y = −(b/fls)·(1 + z·fls'/fls) where fvs is not clamped.
  const double dfvs = (raw > 0.0 && raw < p.fvs_max) ? -(b / fls) * (1.0 + z * dfls / fls) : 0.0;
  if (fvs > 1.0) {
    const double den = 22.7 * fvs - 85.5;
    *dfdy = 62.8 / (den * den) * dfvs;
    return (1.0 - fvs) / den;
  }
  const double den = -62.8 * fvs - 1.0;
  *dfdy = 63.8 / (den * den) * dfvs;
  return (1.0 - fvs) / den;
}

double intrafusalVelocity(const SpindleParams& p, double x, double y, double fusimotor) {
  double dfdy;
  return intrafusalVelocity(p, x, y, fusimotor, &dfdy);
}

namespace {
// One implicit stage: S = B + c·f(S) with c = h·γ for the drive (x, i); returns K = f(S).
void spindleStage(const SpindleParams& p, const double* base, double c, double x, double fusimotor, double* S,
                  double* K, double* dfdy_out) {
  // y: g(Y) = Y − B_y − c·f(Y) is increasing (f' ≤ 0); f in [−1, 1.79] brackets the root.
  double lo = base[0] - c * 1.0, hi = base[0] + c * 1.8;
  double Y = base[0], dfdy = 0;
  double f = intrafusalVelocity(p, x, Y, fusimotor, &dfdy);
  for (int it = 0; it < 100; ++it) {
    const double g = Y - base[0] - c * f;
    if (g > 0) hi = Y; else lo = Y;
    if (g == 0.0 || hi - lo <= 4e-16 * std::max(1.0, std::abs(Y))) break;
    double next = Y - g / (1.0 - c * dfdy);
    if (!(next >= lo && next <= hi)) next = 0.5 * (lo + hi);  // closed: the root may be an end (f clamped)
    if (std::abs(next - Y) <= 1e-16 * std::max(1.0, std::abs(Y))) {
      Y = next;
      f = intrafusalVelocity(p, x, Y, fusimotor, &dfdy);
      break;
    }
    Y = next;
    f = intrafusalVelocity(p, x, Y, fusimotor, &dfdy);
  }
  S[0] = Y;
  K[0] = f;
  *dfdy_out = dfdy;
  // The filter, a cascade of first-order sections driven by z = x − Y: each stage equation
  // X = B + c·p·(u − X) solved in turn.
  const double z = x - Y;
  S[1] = (base[1] + c * p.s1.pole * z) / (1.0 + c * p.s1.pole);
  const double u1 = leadLagOutput(p.s1, z, S[1]);
  S[2] = (base[2] + c * p.s2.pole * u1) / (1.0 + c * p.s2.pole);
  const double u2 = leadLagOutput(p.s2, u1, S[2]);
  S[3] = (base[3] + c * p.low_pass * u2) / (1.0 + c * p.low_pass);
  K[1] = p.s1.pole * (z - S[1]);
  K[2] = p.s2.pole * (u1 - S[2]);
  K[3] = p.low_pass * (u2 - S[3]);
}
}  // namespace

double spindleStep(const SpindleParams& p, const double* s0, double h, double x_a, double i_a, double x_b,
                   double i_b, double* s1) {
  constexpr double g = kSpindleSdirkGamma;
  double S[4], K1[4], K2[4], base[4], J1, J2;
  spindleStage(p, s0, h * g, x_a, i_a, S, K1, &J1);
  for (int k = 0; k < 4; ++k) base[k] = s0[k] + h * (1.0 - g) * K1[k];
  spindleStage(p, base, h * g, x_b, i_b, s1, K2, &J2);  // stiffly accurate: the step's end is stage 2
  // The estimate filtered by (I − h·γ·J)⁻¹ with J's diagonal (Hairer & Wanner IV.8): unfiltered,
  // it overstates the error of stiff components by their stiffness.
  const double J[4] = {J2, -p.s1.pole, -p.s2.pole, -p.low_pass};
  double err = 0;
  for (int k = 0; k < 4; ++k) err = std::max(err, std::abs(h * g * (K2[k] - K1[k])) / (1.0 - h * g * J[k]));
  return err;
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
