#pragma once
// First-order sections for the sensory filters of He et al. (2001), realised in state space so
// that a cascade of them is a set of ODE states:
//   lead-lag  H(s) = (1 + s/z)/(1 + s/p):  dx/dt = p·(u − x),  y = (p/z)·u + (1 − p/z)·x
//   low-pass  H(s) = 1/(1 + s/p):          dx/dt = p·(u − x),  y = x
// Both have DC gain 1; the lead-lag's high-frequency gain is p/z.

namespace fetalsim::muscles {

struct LeadLag {
  double zero;  ///< rad/s
  double pole;  ///< rad/s
};

inline double leadLagStateDot(const LeadLag& s, double u, double x) { return s.pole * (u - x); }
inline double leadLagOutput(const LeadLag& s, double u, double x) {
  const double r = s.pole / s.zero;
  return r * u + (1.0 - r) * x;
}

}  // namespace fetalsim::muscles
