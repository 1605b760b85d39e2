#pragma once
// What the run loop (Simulation) needs of an integrator: restart at (t0, y0), one step at a
// time never past a stop, an interpolant (value and slope) over the last step, counters.
// Implementations: CvodeDriver (cvode_driver.h: Adams, BDF), Simbody's Runge-Kutta-Merson and
// CPodes (BDF, Adams) on fetalsim's whole state (simbody_integrator.cc), and semi-implicit
// Euler at a fixed step (semi_implicit_euler.cc). makeIntegrator() picks one from
// SolverOptions::method.

#include <cstddef>
#include <functional>
#include <memory>

namespace fetalsim::dynamics {

struct SolverOptions;  // cvode_driver.h
struct SolverStats;    // cvode_driver.h
class Multibody;       // multibody.h

/// f(t, y, ydot) -> 0 (fine), > 0 (recoverable: retry smaller step), < 0 (unrecoverable).
/// (The same type as cvode_driver.h's RhsFunction.)
using RhsFunction = std::function<int(double t, const double* y, double* ydot)>;

class Integrator {
 public:
  virtual ~Integrator() = default;

  /// (Re)start the integration at (t0, y0): the integrator forgets its history (step size,
  /// order, interpolant). Used at the start, at checkpoints and at breakpoints, so an
  /// interrupted run restarts exactly as a continuous one does.
  virtual void reinit(double t0, const double* y0) = 0;
  /// Take one step, never past tstop. Returns the time reached; y() is the state.
  virtual double step(double tstop) = 0;
  /// Where the integration is headed beyond tstop, for a method whose first step after a
  /// (re)start depends on it (CVODE's initial step estimate bounds h by the distance to its
  /// output time): the caller's next stop other than the end of the run, so that the steps do
  /// not depend on the run's duration (a run is then the prefix of a longer one). Not past
  /// tstop: no effect. Others ignore it.
  virtual void setHorizon(double) {}
  /// Whether the last step ended exactly at its tstop.
  virtual bool reachedStop() const = 0;
  /// k-th derivative (k = 0, 1) of the integrator's interpolant at t within the last step.
  virtual void interpolate(double t, int k, double* out) const = 0;

  virtual double t() const = 0;
  virtual const double* y() const = 0;
  virtual std::size_t size() const = 0;
  /// Counters so far (all segments since construction); 0 where a counter does not apply.
  virtual SolverStats stats() const = 0;
  /// Index of the component with the largest weighted local error estimate of the last step
  /// attempted (size() for an integrator that does not say).
  virtual std::size_t largestErrorComponent() const = 0;
  /// Last step size taken and current order (0 where the integrator does not say).
  virtual double lastStep() const = 0;
  virtual int lastOrder() const = 0;

  /// Whether interpolate(t, 1) is the derivative of an interpolant of the method's order (so
  /// that a sample may read u̇ from it instead of evaluating the RHS): CVODE's.
  virtual bool interpolatesDerivative() const { return false; }
  /// Whether the last call of the RHS function before step() returns is the corrector's
  /// last evaluation, at the time step() returns and at a state within the corrector's
  /// convergence tolerance of the accepted one (difference quotients go through the
  /// separate RHS given for them): CVODE's, except Newton with the dense solver (whose
  /// difference quotients CVODE takes through the RHS function itself).
  virtual bool evaluatesAtStepEnd() const { return false; }
};

/// What an integrator may know of the model beyond f: the state size and, for semi-implicit
/// Euler, where q and u are and the tree that gives q̇ = N(q)·u.
struct IntegratorModel {
  std::size_t n = 0;
  const Multibody* body = nullptr;  ///< null: no mechanics (pure delay equations)
  std::size_t q_offset = 0, nq = 0, u_offset = 0, nu = 0;
  double min_delay = 0;  ///< smallest non-zero delay (0: none); a fixed step must be below it
};

/// The integrator SolverOptions::method names. Throws std::invalid_argument naming
/// solver.fixed_step if semi-implicit Euler's step is not > 0 or not below the smallest delay.
/// dq_rhs (the same function as rhs, or empty: rhs) is what difference quotients (Jacobians,
/// Jacobian-vector products) call, so that rhs itself sees only the corrector's evaluations;
/// jacobian_rhs (empty: dq_rhs) what the columns of CVODE's block Jacobian call (each an
/// evaluation a difference-quotient increment away from the last evaluation of rhs or dq_rhs).
std::unique_ptr<Integrator> makeIntegrator(const IntegratorModel& model, const SolverOptions& options,
                                           RhsFunction rhs, RhsFunction dq_rhs = {}, RhsFunction jacobian_rhs = {});

/// Simbody's integrators (simbody_integrator.cc) and semi-implicit Euler
/// (semi_implicit_euler.cc), for makeIntegrator().
std::unique_ptr<Integrator> makeSimbodyIntegrator(std::size_t n, const SolverOptions& options, RhsFunction rhs);
std::unique_ptr<Integrator> makeSemiImplicitEuler(const IntegratorModel& model, const SolverOptions& options,
                                                  RhsFunction rhs);

}  // namespace fetalsim::dynamics
