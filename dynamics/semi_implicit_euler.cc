// Semi-implicit (symplectic) Euler at a fixed step h = solver.fixed_step: the scheme of ODE
// (the engine of Mori & Kuniyoshi 2010) and of MuJoCo's default integrator.
//   u_{n+1} = u_n + h·u̇(t_n, y_n)
//   q_{n+1} = q_n + h·N(q_n)·u_{n+1}      (then the quaternions are renormalised)
//   z_{n+1} = z_n + h·ż(t_n, y_n)         (every other state: explicit Euler)
// One RHS evaluation per step. Without a multibody (pure delay equations) it is explicit
// Euler. Steps lie on the grid t_s + k·h from the last restart or stop t_s; the last step
// before a stop is shortened (or stretched by at most 1e-9·h) to land on it exactly.
//
// interpolate(): linear in y over the step (the scheme's own order); k = 1 gives the step's
// difference quotient (y_{n+1} - y_n)/h, which is also the slope the delay lines record.
#include <cmath>
#include <stdexcept>
#include <string>
#include <vector>

#include "dynamics/cvode_driver.h"
#include "dynamics/integrator.h"
#include "dynamics/multibody.h"

namespace fetalsim::dynamics {

namespace {

class SemiImplicitEuler final : public Integrator {
 public:
  SemiImplicitEuler(const IntegratorModel& m, const SolverOptions& o, RhsFunction rhs)
      : m_(m), h_(o.fixed_step), rhs_(std::move(rhs)), y_(m.n, 0.0), y_prev_(m.n, 0.0), ydot_(m.n, 0.0),
        qdot_(m.nq, 0.0), scratch_(nullptr, nullptr) {
    if (m.n == 0) throw std::invalid_argument("semi-implicit Euler: empty state vector");
    if (m_.body) scratch_ = m_.body->makeScratch();
    explicit_.assign(m.n, true);
    if (m_.body) {
      for (std::size_t i = 0; i < m.nq; ++i) explicit_[m.q_offset + i] = false;
      for (std::size_t i = 0; i < m.nu; ++i) explicit_[m.u_offset + i] = false;
    }
  }

  void reinit(double t0, const double* y0) override {
    if (initialised_) ++reinits_;
    initialised_ = true;
    t_ = t_prev_ = grid_t0_ = t0;
    grid_k_ = 0;
    std::copy(y0, y0 + m_.n, y_.begin());
    y_prev_ = y_;
    reached_stop_ = false;
  }

  double step(double tstop) override {
    if (!initialised_) throw std::logic_error("semi-implicit Euler: step before reinit");
    const bool land = tstop - t_ <= h_ * (1 + 1e-9);
    const double t_next = land ? tstop : grid_t0_ + static_cast<double>(grid_k_ + 1) * h_;
    const double h = t_next - t_;
    ++rhs_evals_;
    const int rc = rhs_(t_, y_.data(), ydot_.data());
    if (rc != 0)
      throw SolverError("semi_implicit_euler: the right-hand side failed (" + std::to_string(rc) + ") at t = " +
                            std::to_string(t_) + " s; a fixed-step method cannot retry with a smaller step",
                        rc, t_);
    for (std::size_t i = 0; i < m_.n; ++i)
      if (!std::isfinite(ydot_[i]))
        throw SolverError("semi_implicit_euler: non-finite derivative of state " + std::to_string(i) + " at t = " +
                              std::to_string(t_) + " s (solver.fixed_step = " + std::to_string(h_) + " s too large?)",
                          1, t_);
    y_prev_.swap(y_);  // y_prev_ = y_n; y_ is rewritten below
    for (std::size_t i = 0; i < m_.n; ++i)
      if (explicit_[i]) y_[i] = y_prev_[i] + h * ydot_[i];
    if (m_.body) {
      for (std::size_t i = 0; i < m_.nu; ++i)
        y_[m_.u_offset + i] = y_prev_[m_.u_offset + i] + h * ydot_[m_.u_offset + i];
      m_.body->multiplyByN(*scratch_, t_, y_prev_.data() + m_.q_offset, y_.data() + m_.u_offset, qdot_.data());
      for (std::size_t i = 0; i < m_.nq; ++i) y_[m_.q_offset + i] = y_prev_[m_.q_offset + i] + h * qdot_[i];
      m_.body->normalizeQuaternions(y_.data() + m_.q_offset);
    }
    t_prev_ = t_;
    t_ = t_next;
    ++steps_;
    if (land) {
      grid_t0_ = t_;  // a stop that keeps the integrator going (a discrete update): a new grid
      grid_k_ = 0;
    } else {
      ++grid_k_;
    }
    reached_stop_ = land;
    return t_;
  }

  bool reachedStop() const override { return reached_stop_; }

  void interpolate(double t, int k, double* out) const override {
    const double h = t_ - t_prev_;
    if (!(h > 0)) {
      for (std::size_t i = 0; i < m_.n; ++i) out[i] = k == 0 ? y_[i] : 0.0;
      return;
    }
    if (k == 0) {
      const double s = (t - t_prev_) / h;
      for (std::size_t i = 0; i < m_.n; ++i) out[i] = y_prev_[i] + s * (y_[i] - y_prev_[i]);
    } else {
      for (std::size_t i = 0; i < m_.n; ++i) out[i] = (y_[i] - y_prev_[i]) / h;
    }
  }

  double t() const override { return t_; }
  const double* y() const override { return y_.data(); }
  std::size_t size() const override { return m_.n; }
  SolverStats stats() const override {
    SolverStats s;
    s.steps = steps_;
    s.rhs_evals = rhs_evals_;
    s.reinits = reinits_;
    return s;
  }
  std::size_t largestErrorComponent() const override { return size(); }
  double lastStep() const override { return t_ - t_prev_; }
  int lastOrder() const override { return 1; }

 private:
  IntegratorModel m_;
  double h_;
  RhsFunction rhs_;
  std::vector<double> y_, y_prev_, ydot_, qdot_;
  std::vector<bool> explicit_;  // states advanced by explicit Euler (not q, u)
  std::unique_ptr<Multibody::Scratch, void (*)(Multibody::Scratch*)> scratch_;
  double t_ = 0, t_prev_ = 0, grid_t0_ = 0;
  long grid_k_ = 0;
  bool initialised_ = false, reached_stop_ = false;
  long steps_ = 0, rhs_evals_ = 0, reinits_ = 0;
};

}  // namespace

std::unique_ptr<Integrator> makeSemiImplicitEuler(const IntegratorModel& model, const SolverOptions& options,
                                                  RhsFunction rhs) {
  return std::make_unique<SemiImplicitEuler>(model, options, std::move(rhs));
}

}  // namespace fetalsim::dynamics
