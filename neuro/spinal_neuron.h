#pragma once
// Spinal neuron as a linear filter (KS06 eq. 19; MODEL.md §5.1), used for α and γ motor
// neurons, spindle interneurons S0 and tactile interneurons IN:
//   o(s)/i(s) = (1 + s/33 + (s/33)²) / (1 + 2·s/58 + (s/58)²)
// Realised with two states scaled so that w1 = input at steady state:
//   w1' = 58·w2,  w2' = 58·(u − w1) − 116·w2,  o = c1·w1 + c2·w2 + d·u
// with d = (58/33)², c1 = 1 − d, c2 = (58²/33 − 116·d)·58/58². DC gain 1. The summed input is
// clipped to [0, 1] before the filter and the output after it (KS06).

#include <algorithm>

namespace fetalsim::neuro {

struct SpinalFilter {
  static constexpr double w = 58.0;
  static constexpr double d = (58.0 / 33.0) * (58.0 / 33.0);
  static constexpr double c1 = 1.0 - d;
  static constexpr double c2 = (58.0 * 58.0 / 33.0 - 116.0 * d) * 58.0 / (58.0 * 58.0);
};

inline double clip01(double v) { return std::clamp(v, 0.0, 1.0); }

/// State derivatives for the (already clipped) input u.
inline void spinalNeuronDot(double u, const double* s, double* s_dot) {
  s_dot[0] = SpinalFilter::w * s[1];
  s_dot[1] = SpinalFilter::w * (u - s[0]) - 2.0 * SpinalFilter::w * s[1];
}
/// Output before clipping; clip01() of it is the neuron's rate.
inline double spinalNeuronRaw(double u, const double* s) {
  return SpinalFilter::c1 * s[0] + SpinalFilter::c2 * s[1] + SpinalFilter::d * u;
}
inline double spinalNeuronOutput(double u, const double* s) { return clip01(spinalNeuronRaw(u, s)); }

}  // namespace fetalsim::neuro
