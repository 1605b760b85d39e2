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
#include <limits>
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
/// Jacobian taken as 0): a modified Newton iteration, no Krylov iterations. Structured: a
/// direct solve with the structured Jacobian (SolverOptions::jacobian_groups): the mechanics
/// block's rows and columns, plus the diagonal blocks of the grouped states; see
/// docs/integrators.md.
enum class LinearSolver { Dense, Spgmr, Block, Structured };

/// States [offset, offset + size) whose Jacobian splits into groups of group_size consecutive
/// states, each coupled within an RHS evaluation only to itself and to the mechanics block
/// (the leading precondition_block states). See Engine::jacobianGroups.
struct StateGroups {
  std::size_t offset = 0, size = 0, group_size = 0;
};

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
  /// Newton: most steps between Jacobian evaluations (CVodeSetJacEvalFrequency); 0: CVODE's 51.
  long jacobian_max_age = 0;
  /// The columns of the block solver's difference-quotient Jacobian as their own evaluations
  /// (EvalContext::jacobian_column: the self-contact's depths linearised about the last
  /// evaluation) or as ordinary ones. Read by the Simulation, which gives the driver its
  /// column function.
  bool linearised_jacobian_columns = true;
  /// BDF + SPGMR: precondition with P = I − γ·J_B, J_B the dense Jacobian of the leading
  /// `precondition_block` states (the mechanics: q and u), by finite differences at each
  /// preconditioner setup; identity for the rest. 0: no preconditioner.
  std::size_t precondition_block = 0;
  /// The structured Jacobian (LinearSolver::Structured, or SPGMR with structured_preconditioner):
  /// J ≈ [J_mm 0; J_km J_kk] with m = the leading precondition_block states (their columns by
  /// finite differences, every row kept), J_kk block diagonal over these groups (by coloured
  /// finite differences: as many RHS evaluations as the largest group), 0 for states in no
  /// group. I − γJ is then block lower-triangular: an LU of the mechanics, then small LUs.
  std::vector<StateGroups> jacobian_groups;
  /// SPGMR: precondition with the structured P instead of the mechanics block alone.
  bool structured_preconditioner = false;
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
  long jac_evals = 0;  ///< Jacobian (or preconditioner Jacobian) evaluations, not refactorisations
  long reinits = 0;
  SolverStats& operator+=(const SolverStats& o);
  SolverStats& operator-=(const SolverStats& o);  ///< the counters since o (o taken earlier)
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
  /// dq_rhs: what the difference quotients call (empty: rhs); jacobian_rhs: what the columns
  /// of the block solver's difference-quotient Jacobian call (empty: dq_rhs).
  CvodeDriver(std::size_t n, const SolverOptions& options, RhsFunction rhs, RhsFunction dq_rhs = {},
              RhsFunction jacobian_rhs = {});
  ~CvodeDriver() override;
  CvodeDriver(const CvodeDriver&) = delete;
  CvodeDriver& operator=(const CvodeDriver&) = delete;

  /// (Re)start the integration at (t0, y0): the integrator forgets its history. Used at the
  /// start, at checkpoints and at breakpoints, so an interrupted run restarts exactly as a
  /// continuous one does.
  void reinit(double t0, const double* y0) override;

  /// Take one internal step, never past tstop. Returns the time reached; y() is the state.
  double step(double tstop) override;
  void setHorizon(double t) override { horizon_ = t; }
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
  bool interpolatesDerivative() const override { return true; }
  bool evaluatesAtStepEnd() const override;

  /// The structured Jacobian at (t, y), by the finite differences the structured solve uses
  /// (SolverOptions::jacobian_groups), for tests and diagnostics: J_mm (m × m), J_km (every
  /// grouped state's row × m, the groups' states in order) and the groups' diagonal blocks
  /// (group after group), each row-major. Touches none of the integration's data. Throws
  /// std::logic_error if the driver has no structured solve or preconditioner.
  struct StructuredJacobian {
    std::vector<double> mm, km, groups;
  };
  StructuredJacobian structuredJacobian(double t, const double* y) const;

 private:
  static int rhsCallback(double t, void* y, void* ydot, void* user);
  static int dqRhsCallback(double t, void* y, void* ydot, void* user);
  static int callRhs(CvodeDriver* self, const RhsFunction& f, double t, void* yv, void* ydotv);
  static int precSetup(double t, void* y, void* fy, int jok, int* jcur, double gamma, void* user);
  static int precSolve(double t, void* y, void* fy, void* r, void* z, double gamma, double delta, int lr,
                       void* user);
  struct Preconditioner;
  std::unique_ptr<Preconditioner> prec_;
  // The finite-difference Jacobian into P at (t, y), fy = f(t, y): 0, or the RHS's code
  // (an exception is stored in *pending and -1 returned).
  static int formJacobian(Preconditioner& P, const RhsFunction& rhs, std::size_t n, double t, const double* y,
                          const double* fy, std::exception_ptr* pending);
  void check(int flag, const char* call) const;
  SolverStats currentSegmentStats() const;

  struct Handles;
  std::size_t n_;
  SolverOptions options_;
  RhsFunction rhs_;
  RhsFunction dq_rhs_;       // rhs_ unless the constructor was given another
  RhsFunction jacobian_rhs_;  // dq_rhs_ unless the constructor was given another
  bool separate_dq_ = false;  // dq_rhs_ was given
  std::unique_ptr<Handles> h_;
  double t_ = 0.0;
  bool initialised_ = false;
  bool reached_stop_ = false;
  double horizon_ = -std::numeric_limits<double>::infinity();  // setHorizon(): unset
  double t_start_ = 0;            // the last (re)start, for a first step taken again
  std::vector<double> y_start_;
  SolverStats previous_;  // counters of finished segments
  std::exception_ptr pending_;
};

}  // namespace fetalsim::dynamics
