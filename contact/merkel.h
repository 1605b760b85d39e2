#pragma once
// Merkel cell (slowly adapting mechanoreceptor; M10 §III-C; MODEL.md §3.2): the pressure p at
// the tactile point maps to a saturating drive s = p/(p + p_half), low-pass filtered with a
// 50 Hz cut-off: τ_M·dx/dt = s − x, τ_M = 1/(2π·50) s. x ∈ [0, 1] is the output.

#include <cmath>

namespace fetalsim::contact {

struct MerkelParams {
  double p_half = 20.0;      ///< Pa
  double cutoff_hz = 50.0;   ///< Hz
  double tau() const { return 1.0 / (2.0 * M_PI * cutoff_hz); }
};

inline double merkelDrive(const MerkelParams& m, double p) { return p > 0 ? p / (p + m.p_half) : 0.0; }
inline double merkelDot(const MerkelParams& m, double drive, double x) { return (drive - x) / m.tau(); }

}  // namespace fetalsim::contact
