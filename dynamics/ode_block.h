#pragma once
// An ODE block: a group of continuous states with a pure derivative function. Each block
// declares its size, the signals it exports (for other blocks to read, at once or delayed)
// and the delayed signals it reads, once, when the model is built; the engine gives it a fixed
// slice of y and resolves its reads to delay-line columns. Adding a kind of block means writing
// one subclass and registering it with Engine::addBlock.
//
// During an RHS evaluation a block sees an EvalContext: the time, its own slice of y, the
// current value of every signal, its delayed reads (in declaration order) and the segments'
// kinematics. It must not keep state between evaluations: CVODE evaluates trial points that it
// may reject.

#include <cstddef>
#include <random>
#include <string>
#include <vector>

#include "dynamics/forces.h"
#include "dynamics/kinematics.h"

namespace fetalsim::dynamics {

/// A signal read at t - delay (delay >= 0, seconds). Signal names are "block.signal".
struct DelayedRead {
  std::string signal;
  double delay = 0;
};

struct EvalContext {
  double t = 0;
  const double* signals_now = nullptr;  ///< every signal at t, engine order
  const double* delayed = nullptr;      ///< this block's reads, declaration order
  const BodyKinematics* kinematics = nullptr;
};

class OdeBlock {
 public:
  virtual ~OdeBlock() = default;
  virtual std::string name() const = 0;
  virtual std::size_t stateSize() const = 0;
  virtual std::vector<std::string> stateNames() const = 0;
  /// Initial values of the block's states; random draws come from the run's generator.
  virtual void initialState(std::mt19937_64& rng, double* y0) const = 0;

  /// Names of the exported signals (without the block prefix).
  virtual std::vector<std::string> signalNames() const { return {}; }
  /// Values of the exported signals at the block's state and, if ydot is not null, their time
  /// derivatives (for the delay lines' Hermite slopes).
  virtual void signals(double t, const double* y, const double* ydot, double* values,
                       double* slopes) const {}
  virtual std::vector<DelayedRead> delayedReads() const { return {}; }

  /// Stage 6: the block's derivatives.
  virtual void derivatives(const EvalContext& ctx, const double* y, double* ydot) const = 0;
  /// Stage 7: forces the block applies to the body (into its own buffer), if any.
  virtual bool appliesForces() const { return false; }
  virtual void forces(const EvalContext& ctx, const double* y, ForceBuffer& out) const {}
};

}  // namespace fetalsim::dynamics
