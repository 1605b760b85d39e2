#include "dynamics/linear_delay_block.h"

namespace fetalsim::dynamics {

void LinearDelayBlock::signals(const EvalContext&, const double* y, const double* ydot, double* values,
                               double* slopes) const {
  values[0] = y[0];
  if (slopes && ydot) slopes[0] = ydot[0];
}

std::vector<DelayedRead> LinearDelayBlock::delayedReads() const {
  std::vector<DelayedRead> r;
  for (const auto& t : p_.terms) r.push_back({t.signal, t.delay});
  return r;
}

void LinearDelayBlock::derivatives(const EvalContext& ctx, const double* y, double* ydot) const {
  double f = p_.a * y[0];
  for (std::size_t k = 0; k < p_.terms.size(); ++k) f += p_.terms[k].gain * ctx.delayed[k];
  ydot[0] = f;
}

}  // namespace fetalsim::dynamics
