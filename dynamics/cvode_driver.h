#pragma once
// CVODE driver: one state vector, Adams (fixed-point iteration) or BDF (Newton with a dense
// direct solver or matrix-free SPGMR), stepped one internal step at a time so that the engine
// can record delay lines and take samples after every accepted step.
//
// Every CVODE call's flag is checked and turned into a SolverError naming the call. The RHS
// callback never lets an exception escape into CVODE: an exception is stored, CVODE is told
// the failure is unrecoverable (-1), and the exception is rethrown from the driver call. A
// non-finite derivative is reported as recoverable (+1) so that CVODE retries with a smaller
// step.

#include <cstddef>
#include <exception>
#include <functional>
#include <memory>
#include <stdexcept>
#include <string>
#include <vector>
#include "dynamics/integrator.h"

namespace fetalsim::dynamics {

/// Adams, Bdf: CVODE (this driver). The others: integrator.h's makeIntegrator() (Simbody's
/// Runge-Kutta-Merson, CPodes BDF + Newton, CPodes Adams + functional iteration; semi-implicit
/// Euler at solver.fixed_step).
enum class Method { Adams, Bdf, RkMerson, CpodesBdf, CpodesAdams, SemiImplicitEuler };
/// Newton's linear solver. Dense: CVODE's dense direct solver on a difference-quotient
/// Jacobian of the whole state. Spgmr: matrix-free GMRES, preconditioned by the mechanics
/// block (precondition_block). Block: a direct solve with that block alone: (I − γ·J_B)⁻¹ on
/// the leading states (the dense LU of the preconditioner), the identity on the rest (their
/// Jacobian taken as 0): a modified Newton iteration, no Krylov iterations.
enum class LinearSolver { Dense, Spgmr, Block };

enum class Iteration { Auto, FixedPoint, Newton };

struct SolverOptions {
  Method method = Method::Adams;
  LinearSolver linear_solver = LinearSolver::Dense;  ///< used by Newton iteration only
  double rtol = 1e-6;
  double atol = 1e-8;
  std::vector<double> atol_per_state;  ///< one per state (empty: atol for every state)
  double max_step = 0.0;      ///< 0: no limit
  double initial_step = 0.0;  ///< 0: CVODE estimates it
  double fixed_step = 1e-4;   ///< s, semi-implicit Euler's step (> 0, below the smallest delay)
  long max_num_steps = 10000000;  ///< most steps between two stops (enforced by Simulation)
  int max_order = 0;            ///< 0: method default (Adams 12, BDF 5)
  /// BDF + SPGMR: precondition with P = I − γ·J_B, J_B the dense Jacobian of the leading
  /// `precondition_block` states (the mechanics: q and u), by finite differences at each
  /// preconditioner setup; identity for the rest. 0: no preconditioner.
  std::size_t precondition_block = 0;
  /// The corrector's iteration. Auto: fixed point for Adams, Newton for BDF. Newton for
  /// Adams (with the linear solver above) converges however stiff the problem is, but
  /// Adams-Moulton's own stability region still bounds the step above order 2.
  Iteration iteration = Iteration::Auto;
  bool newton() const {
    return iteration == Iteration::Newton || (iteration == Iteration::Auto && method == Method::Bdf);
  }
};

/// CVODE's counters. Cumulative over re-initialisations (CVodeReInit resets CVODE's own).
struct SolverStats {
  long steps = 0;
  long rhs_evals = 0;            ///< including those for difference-quotient Jacobians
  long error_test_fails = 0;
  long nonlin_iters = 0;
  long nonlin_conv_fails = 0;
  long lin_iters = 0;
  long lin_conv_fails = 0;
  long jac_evals = 0;
  long reinits = 0;
  SolverStats& operator+=(const SolverStats& o);
};

/// A CVODE failure: names the call and CVODE's flag, and the time reached.
class SolverError : public std::runtime_error {
 public:
  /// `message` is the whole text (which call, CVODE's flag name and message, the time).
  SolverError(const std::string& message, int flag, double t);
  int flag() const { return flag_; }
  double time() const { return t_; }

 private:
  int flag_;
  double t_;
};


class CvodeDriver : public Integrator {
 public:
  CvodeDriver(std::size_t n, const SolverOptions& options, RhsFunction rhs);
  ~CvodeDriver() override;
  CvodeDriver(const CvodeDriver&) = delete;
  CvodeDriver& operator=(const CvodeDriver&) = delete;

  /// (Re)start the integration at (t0, y0): the integrator forgets its history. Used at the
  /// start, at checkpoints and at breakpoints, so an interrupted run restarts exactly as a
  /// continuous one does.
  void reinit(double t0, const double* y0) override;

  /// Take one internal step, never past tstop. Returns the time reached; y() is the state.
  double step(double tstop) override;
  /// Whether the last step ended exactly at its tstop.
  bool reachedStop() const override { return reached_stop_; }

  /// k-th derivative of CVODE's interpolating polynomial at t within the last step.
  void interpolate(double t, int k, double* out) const override;

  double t() const override { return t_; }
  const double* y() const override;
  std::size_t size() const override { return n_; }
  const SolverOptions& options() const { return options_; }
  /// Counters so far (all segments since construction).
  SolverStats stats() const override;
  /// Index of the component with the largest weighted local error estimate of the last step
  /// (what limits the step size: an integrator-study diagnostic).
  std::size_t largestErrorComponent() const override;
  /// Last step size taken and current order.
  double lastStep() const override;
  int lastOrder() const override;

 private:
  static int rhsCallback(double t, void* y, void* ydot, void* user);
  static int precSetup(double t, void* y, void* fy, int jok, int* jcur, double gamma, void* user);
  static int precSolve(double t, void* y, void* fy, void* r, void* z, double gamma, double delta, int lr,
                       void* user);
  struct Preconditioner;
  std::unique_ptr<Preconditioner> prec_;
  void check(int flag, const char* call) const;
  SolverStats currentSegmentStats() const;

  struct Handles;
  std::size_t n_;
  SolverOptions options_;
  RhsFunction rhs_;
  std::unique_ptr<Handles> h_;
  double t_ = 0.0;
  bool initialised_ = false;
  bool reached_stop_ = false;
  SolverStats previous_;  // counters of finished segments
  std::exception_ptr pending_;
};

}  // namespace fetalsim::dynamics
