#pragma once
// Muscle spindle, group Ia only (He et al. 2001 via KS06 §3.4; MODEL.md §4.3). The extrafusal
// length x = 0.05·l (reference-muscle metres), the intrafusal fibre length y (a state) and the
// sensory-region length z = x − y. The Ia rate is z passed through a linear filter:
//   Ia(s)/z(s) = 320e3·(1 + s/7.23)(1 + s/74.07) / ((1 + s/12.46)(1 + s/123.28)(1 + s/250))
// realised as lead-lag(7.23, 12.46) → lead-lag(74.07, 123.28) → low-pass(250): three states,
// output Ia = 320e3·x3 pulses/s (strictly proper, so its slope is known). Ia is not clipped.

#include "muscles/lead_lag.h"

namespace fetalsim::muscles {

struct SpindleParams {
  double gain = 320e3;  ///< pulses/s per metre of sensory-region length
  LeadLag s1{7.23, 12.46};
  LeadLag s2{74.07, 123.28};
  double low_pass = 250.0;  ///< rad/s
  /// Guards on the intrafusal velocity law (CHOICE, MODEL.md is silent): the branch for
  /// fvs > 1 is singular at fvs = 85.5/22.7 ≈ 3.77 and the branch for fvs <= 1 at fvs ≈ −0.016.
  /// fvs is clamped to [0, fvs_max] in the velocity law (a slack sensory region, z < 0, pulls
  /// nothing; fvs_max keeps the rate finite at (1 − 3.7)/(22.7·3.7 − 85.5) ≈ 1.79 m/s).
  double fvs_max = 3.7;
};

/// b = 99/(1 + 0.08·i), i the fusimotor drive (pulses/s).
inline double spindleB(double fusimotor) { return 99.0 / (1.0 + 0.08 * fusimotor); }
/// fls(ls) = 0.0009197·exp(400·ls) for ls < 0.0025, ls otherwise (continuous at 0.0025).
double spindleFls(double ls);
/// dy/dt of the intrafusal fibre length (m/s) for extrafusal x, intrafusal y, drive i.
double intrafusalVelocity(const SpindleParams& p, double x, double y, double fusimotor);
/// Steady-state sensory-region length at constant x for the given drive (for initial states):
/// z with b·z = fls(y − 0.035), y = x − z (solved by bisection; exact to 1e-15 m).
double spindleRestingZ(double x, double fusimotor);

/// dy/dt as intrafusalVelocity() and its partial derivative in y (≤ 0; 0 where fvs is clamped).
double intrafusalVelocity(const SpindleParams& p, double x, double y, double fusimotor, double* dfdy);

/// One step of the spindle (the intrafusal length and the Ia filter: s = {y, x1, x2, x3}) by
/// Alexander's two-stage SDIRK method (L-stable, order 2, stiffly accurate; γ = 1 − 1/√2), for
/// the drive (extrafusal length x, fusimotor drive i) at the stage times t + γ·h (x_a, i_a)
/// and t + h (x_b, i_b). The intrafusal law is stiff at short lengths (∂(dy/dt)/∂y reaches
/// −10⁴ /s where fls is small): its stage equation is solved by a safeguarded Newton iteration
/// (dy/dt lies in [−1, 1.79] m/s, which brackets the root), the filter's exactly (a linear
/// cascade). Writes the new state to s1 and returns the embedded error estimate
/// max_k |h·γ·(K2_k − K1_k)| / (1 − h·γ·J_kk) (m): the difference from the first-order
/// solution, filtered by the diagonal of (I − h·γ·J) so that stiff components (J_kk ≪ 0) are
/// not overstated (Hairer & Wanner, Solving ODEs II, IV.8).
constexpr double kSpindleSdirkGamma = 0.29289321881345254;  // 1 − 1/√2
double spindleStep(const SpindleParams& p, const double* s0, double h, double x_a, double i_a, double x_b,
                   double i_b, double* s1);

/// Filter state derivatives for input z; x3 gives Ia = gain·x3.
void iaFilterDot(const SpindleParams& p, double z, const double* xf, double* xf_dot);
inline double iaRate(const SpindleParams& p, const double* xf) { return p.gain * xf[2]; }

}  // namespace fetalsim::muscles
