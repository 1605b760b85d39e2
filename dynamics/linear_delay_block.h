#pragma once
// A scalar linear delay-differential equation as an ODE block:
//   dz/dt = a·z(t) + Σ_k g_k·s_k(t − D_k)
// where each s_k is any signal of the model (another block's, a joint coordinate, or z itself)
// and D_k >= 0. The block exports z. It serves the delay validation cases (a delay equation
// with a known solution; a delayed feedback through the pipeline) and scenario studies of the
// delay machinery.

#include <string>
#include <vector>

#include "dynamics/ode_block.h"

namespace fetalsim::dynamics {

struct LinearDelayTerm {
  std::string signal;  ///< "block.signal"
  double delay = 0;    ///< s
  double gain = 0;
};

struct LinearDelayParams {
  std::string name = "dde";
  double a = 0;
  double z0 = 0;
  std::vector<LinearDelayTerm> terms;
};

class LinearDelayBlock : public OdeBlock {
 public:
  explicit LinearDelayBlock(LinearDelayParams p) : p_(std::move(p)) {}
  std::string name() const override { return p_.name; }
  double stateOutputRate() const override { return 100.0; }
  std::size_t stateSize() const override { return 1; }
  std::vector<std::string> stateNames() const override { return {"z"}; }
  void initialState(std::mt19937_64&, double* y0) const override { y0[0] = p_.z0; }
  std::vector<std::string> signalNames() const override { return {"z"}; }
  void signals(const EvalContext&, const double* y, const double* ydot, double* values,
               double* slopes) const override;
  std::vector<DelayedRead> delayedReads() const override;
  void derivatives(const EvalContext& ctx, const double* y, double* ydot) const override;

 private:
  LinearDelayParams p_;
};

}  // namespace fetalsim::dynamics
