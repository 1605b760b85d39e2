// Simbody's integrators on fetalsim's whole state: a small SimTK::System whose one custom
// Subsystem owns n continuous "z" states (y itself) and sets ż = f(t, y) from the RHS callback
// in realizeAcceleration. The tree of the model is not Simbody's concern here: the RHS does the
// mechanics itself (Multibody, through the engine), as it does for CVODE.
//
// Methods: rk_merson (RungeKuttaMersonIntegrator: 4th order, embedded error estimate),
// cpodes_bdf (CPodesIntegrator, BDF + Newton with a dense Jacobian by differences) and
// cpodes_adams (CPodes Adams + functional iteration).
//
// Error weighting (Simbody 3.7, SimTKmath/Integrators/src): the RK family measures the local
// error of each z by the weight w_i = min(W_i, 1/|z_i|), W_i the State's z weight (default 1),
// and accepts a step when the weighted RMS norm is at most the accuracy. We set
// W_i = rtol / atol_i, so the error allowed is rtol·max(|z_i|, atol_i/rtol) = max(rtol·|z_i|,
// atol_i): CVODE's rtol·|y| + atol up to a factor below 2. CPodes ignores the z weights: it is
// initialised with relative tolerance = accuracy and a scalar absolute tolerance accuracy/10
// (a fixed choice in CPodesIntegrator.cpp), so solver.atol and atol_per_state do not reach it.
//
// Interpolation: Simbody's Integrator API gives an interpolated state only at report times
// chosen before the step, not at arbitrary times after it. interpolate() is therefore a cubic
// Hermite over the last step from y and ẏ at both ends (third order in the state; its slope at
// the ends is f itself, so the delay lines record exact slopes at the accepted states).
//
// One step per step(): setReturnEveryInternalStep(true), setAllowInterpolation(false) and
// stepTo(tstop), so no step passes tstop (the report time). reinit() builds a new Simbody
// integrator from a fresh copy of the model-stage State: nothing survives a restart.
#include <cmath>
#include <exception>
#include <stdexcept>
#include <string>
#include <vector>

#include <Simbody.h>

#include "dynamics/cvode_driver.h"
#include "dynamics/integrator.h"

namespace fetalsim::dynamics {

namespace {

// The callback a ZSubsystem calls; implemented by SimbodyIntegrator.
class ZOwner {
 public:
  virtual ~ZOwner() = default;
  virtual void evaluate(double t, const double* z, double* zdot) const = 0;
};

class ZGuts : public SimTK::Subsystem::Guts {
 public:
  ZGuts(std::size_t n, const ZOwner* owner) : Guts("fetalsim state", "1"), n_(n), owner_(owner) {}
  ZGuts* cloneImpl() const override { return new ZGuts(*this); }
  int realizeSubsystemTopologyImpl(SimTK::State& s) const override {
    allocateZ(s, SimTK::Vector(static_cast<int>(n_), 0.0));
    return 0;
  }
  int realizeSubsystemAccelerationImpl(const SimTK::State& s) const override {
    const SimTK::Vector& z = getZ(s);
    SimTK::Vector& zdot = updZDot(s);
    owner_->evaluate(s.getTime(), &z[0], &zdot[0]);
    return 0;
  }

 private:
  std::size_t n_;
  const ZOwner* owner_;
};

class ZSubsystem : public SimTK::Subsystem {
 public:
  ZSubsystem(std::size_t n, const ZOwner* owner) { adoptSubsystemGuts(new ZGuts(n, owner)); }
};

class ZSystemGuts : public SimTK::System::Guts {
 public:
  ZSystemGuts() : Guts("fetalsim", "1") {}
  ZSystemGuts* cloneImpl() const override { return new ZSystemGuts(*this); }
};

class ZSystem : public SimTK::System {
 public:
  ZSystem(std::size_t n, const ZOwner* owner) {
    adoptSystemGuts(new ZSystemGuts());
    SimTK::DefaultSystemSubsystem defsub(*this);
    ZSubsystem z(n, owner);
    adoptSubsystem(z);
  }
};

const char* methodName(Method m) {
  switch (m) {
    case Method::RkMerson: return "rk_merson";
    case Method::CpodesBdf: return "cpodes_bdf";
    case Method::CpodesAdams: return "cpodes_adams";
    default: return "?";
  }
}

class SimbodyIntegrator final : public Integrator, private ZOwner {
 public:
  SimbodyIntegrator(std::size_t n, const SolverOptions& options, RhsFunction rhs)
      : n_(n), options_(options), rhs_(std::move(rhs)), system_(n, this),
        y0_(n, 0.0), f0_(n, 0.0), y1_(n, 0.0), f1_(n, 0.0) {
    if (n == 0) throw std::invalid_argument("Simbody integrator: empty state vector");
    if (!options.atol_per_state.empty() && options.atol_per_state.size() != n)
      throw std::invalid_argument("solver atol_per_state has " + std::to_string(options.atol_per_state.size()) +
                                  " values for " + std::to_string(n) + " states");
    system_.realizeTopology();
    model_state_ = system_.getDefaultState();
    system_.realizeModel(model_state_);
    // z weights (see the head of this file): error allowed max(rtol·|z|, atol).
    SimTK::Vector& w = model_state_.updZWeights();
    for (std::size_t i = 0; i < n; ++i) {
      const double a = options.atol_per_state.empty() ? options.atol : options.atol_per_state[i];
      w[static_cast<int>(i)] = options.rtol / std::max(a, 1e-300);
    }
  }

  void reinit(double t0, const double* y0) override {
    if (integ_) {
      if (!initialize_pending_) addSegmentStats();
      ++reinits_;  // restarts after the first start (as CvodeDriver counts them)
    }
    integ_.reset();
    pending_ = nullptr;
    switch (options_.method) {
      case Method::RkMerson: integ_ = std::make_unique<SimTK::RungeKuttaMersonIntegrator>(system_); break;
      case Method::CpodesBdf: {
        auto c = std::make_unique<SimTK::CPodesIntegrator>(system_, SimTK::CPodes::BDF, SimTK::CPodes::Newton);
        if (options_.max_order > 0) c->setOrderLimit(options_.max_order);
        integ_ = std::move(c);
        break;
      }
      case Method::CpodesAdams: {
        auto c = std::make_unique<SimTK::CPodesIntegrator>(system_, SimTK::CPodes::Adams, SimTK::CPodes::Functional);
        if (options_.max_order > 0) c->setOrderLimit(options_.max_order);
        integ_ = std::move(c);
        break;
      }
      default: throw std::logic_error("SimbodyIntegrator: not a Simbody method");
    }
    integ_->setAccuracy(options_.rtol);
    integ_->setReturnEveryInternalStep(true);
    integ_->setAllowInterpolation(false);
    integ_->setProjectEveryStep(false);
    if (options_.max_step > 0) integ_->setMaximumStepSize(options_.max_step);
    if (options_.initial_step > 0) integ_->setInitialStepSize(options_.initial_step);
    // Simbody's initialize() evaluates f at t0; that happens at the first step, so that a
    // restart taken for a restore (after a checkpoint that counted the restart already)
    // evaluates nothing, and the counters of a resumed run equal an uninterrupted run's.
    t0_ = t1_ = t0;
    std::copy(y0, y0 + n_, y1_.begin());
    std::fill(f1_.begin(), f1_.end(), 0.0);
    initialize_pending_ = true;
    reached_stop_ = false;
    stepped_ = false;
  }

  double step(double tstop) override {
    if (!integ_) throw std::logic_error("Simbody integrator: step before reinit");
    if (initialize_pending_) {
      SimTK::State s = model_state_;
      s.setTime(t1_);
      SimTK::Vector& z = s.updZ();
      for (std::size_t i = 0; i < n_; ++i) z[static_cast<int>(i)] = y1_[i];
      guarded("initialize", t1_, [&] { integ_->initialize(s); });
      readEnd();
      initialize_pending_ = false;
    }
    t0_ = t1_;
    y0_.swap(y1_);
    f0_.swap(f1_);
    guarded("stepTo", t0_, [&] {
      // stepTo() first returns StartOfContinuousInterval after initialize(), and CPodes,
      // continued past a stop it returned at (a discrete update that does not restart the
      // integrator), first returns once more at that time: call again until time advances.
      for (int tries = 0; tries < 4; ++tries) {
        const SimTK::Integrator::SuccessfulStepStatus st = integ_->stepTo(tstop);
        if (st != SimTK::Integrator::StartOfContinuousInterval && integ_->getState().getTime() > t0_) break;
      }
    });
    if (!(integ_->getState().getTime() > t0_))  // CPodes goes on with steps where t + h == t
      throw SolverError(std::string(methodName(options_.method)) + ": no progress at t = " + std::to_string(t0_) +
                            " s (the step size fell below the floating-point resolution of t)",
                        -1, t0_);
    readEnd();
    ++steps_;
    stepped_ = true;
    reached_stop_ = t1_ >= tstop;
    return t1_;
  }

  bool reachedStop() const override { return reached_stop_; }

  void interpolate(double t, int k, double* out) const override {
    const double h = t1_ - t0_;
    if (!(h > 0)) {
      for (std::size_t i = 0; i < n_; ++i) out[i] = k == 0 ? y1_[i] : f1_[i];
      return;
    }
    const double d = (t - t0_) / h;
    if (k == 0) {
      // y(d) = h00·y0 + h10·h·f0 + h01·y1 + h11·h·f1
      const double h01 = d * d * (3 - 2 * d), h00 = 1 - h01;
      const double h10 = d * (d - 1) * (d - 1) * h, h11 = d * d * (d - 1) * h;
      for (std::size_t i = 0; i < n_; ++i) out[i] = h00 * y0_[i] + h01 * y1_[i] + h10 * f0_[i] + h11 * f1_[i];
    } else {
      const double g01 = 6 * d * (1 - d) / h, g00 = -g01;
      const double g10 = (1 - d) * (1 - 3 * d), g11 = d * (3 * d - 2);
      for (std::size_t i = 0; i < n_; ++i) out[i] = g00 * y0_[i] + g01 * y1_[i] + g10 * f0_[i] + g11 * f1_[i];
    }
  }

  double t() const override { return t1_; }
  const double* y() const override { return y1_.data(); }
  std::size_t size() const override { return n_; }

  SolverStats stats() const override {
    SolverStats s = previous_;
    s.steps = steps_;
    s.rhs_evals = rhs_evals_;
    s.reinits = reinits_;
    if (integ_ && !initialize_pending_) {  // (Simbody asserts on counters before initialize)
      s.error_test_fails += integ_->getNumErrorTestFailures();
      if (implicit()) {
        s.nonlin_iters += integ_->getNumIterations();
        s.nonlin_conv_fails += integ_->getNumConvergenceTestFailures();
      }
    }
    return s;
  }
  std::size_t largestErrorComponent() const override { return size(); }
  double lastStep() const override { return stepped_ ? t1_ - t0_ : 0.0; }
  int lastOrder() const override { return options_.method == Method::RkMerson ? 4 : 0; }

 private:
  void evaluate(double t, const double* z, double* zdot) const override {
    // After a failure the integrator may retry; the stored error is what the caller sees.
    if (pending_) throw std::runtime_error("earlier failure");
    int rc;
    try {
      ++rhs_evals_;
      rc = rhs_(t, z, zdot);
    } catch (...) {
      pending_ = std::current_exception();
      throw;
    }
    if (rc < 0) {
      pending_ = std::make_exception_ptr(
          SolverError(std::string(methodName(options_.method)) + ": the right-hand side failed unrecoverably at t = " +
                          std::to_string(t) + " s", rc, t));
      throw std::runtime_error("unrecoverable");
    }
    // A recoverable failure: Simbody retries with a smaller step when realize() throws.
    if (rc > 0) throw std::runtime_error("recoverable right-hand-side failure");
    // Simbody's error test does not catch NaN (a NaN norm passes "> 1" as false): refuse the
    // evaluation, which Simbody treats as recoverable too.
    for (std::size_t i = 0; i < n_; ++i)
      if (!std::isfinite(zdot[i])) throw std::runtime_error("non-finite derivative");
  }

  template <class F>
  void guarded(const char* call, double t, F&& f) {
    try {
      f();
    } catch (const std::exception& e) {
      if (pending_) {
        auto p = pending_;
        pending_ = nullptr;
        std::rethrow_exception(p);
      }
      throw SolverError(std::string(methodName(options_.method)) + ": Simbody's Integrator::" + call +
                            " failed after t = " + std::to_string(t) + " s: " + e.what(),
                        -1, t);
    }
  }

  // The state reached and f there (the state is realized through Acceleration by the
  // integrator; realize() is then a no-op).
  void readEnd() {
    const SimTK::State& s = integ_->getState();
    guarded("realize", s.getTime(), [&] { system_.realize(s, SimTK::Stage::Acceleration); });
    t1_ = s.getTime();
    const SimTK::Vector& z = s.getZ();
    const SimTK::Vector& zd = s.getZDot();
    for (std::size_t i = 0; i < n_; ++i) {
      y1_[i] = z[static_cast<int>(i)];
      f1_[i] = zd[static_cast<int>(i)];
    }
  }

  // CPodes iterates its corrector; an explicit RK's "iterations" are one per attempted step.
  bool implicit() const { return options_.method != Method::RkMerson; }

  void addSegmentStats() {
    previous_.error_test_fails += integ_->getNumErrorTestFailures();
    if (implicit()) {
      previous_.nonlin_iters += integ_->getNumIterations();
      previous_.nonlin_conv_fails += integ_->getNumConvergenceTestFailures();
    }
  }

  std::size_t n_;
  SolverOptions options_;
  RhsFunction rhs_;
  ZSystem system_;
  SimTK::State model_state_;
  std::unique_ptr<SimTK::Integrator> integ_;
  std::vector<double> y0_, f0_, y1_, f1_;
  double t0_ = 0, t1_ = 0;
  bool reached_stop_ = false, stepped_ = false, initialize_pending_ = false;
  long steps_ = 0, reinits_ = 0;
  mutable long rhs_evals_ = 0;
  SolverStats previous_;
  mutable std::exception_ptr pending_;
};

}  // namespace

std::unique_ptr<Integrator> makeSimbodyIntegrator(std::size_t n, const SolverOptions& options, RhsFunction rhs) {
  return std::make_unique<SimbodyIntegrator>(n, options, std::move(rhs));
}

}  // namespace fetalsim::dynamics
