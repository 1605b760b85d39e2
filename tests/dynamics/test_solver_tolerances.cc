// Per-state absolute tolerances and the block linear solver of CvodeDriver, on small ODEs with
// exact solutions.
#include <doctest/doctest.h>

#include <cmath>
#include <stdexcept>
#include <vector>

#include "dynamics/cvode_driver.h"

using namespace fetalsim::dynamics;

namespace {
// Relative error of the small, fast component of y1' = -y1, y2' = -50·y2 (y2(0) = 1e-6) at
// t = 0.1, integrated with these options.
double smallComponentError(const SolverOptions& o) {
  CvodeDriver d(2, o, [](double, const double* y, double* f) {
    f[0] = -y[0];
    f[1] = -50.0 * y[1];
    return 0;
  });
  const double y0[2] = {1.0, 1e-6};
  d.reinit(0.0, y0);
  while (d.t() < 0.1) d.step(0.1);
  const double exact = 1e-6 * std::exp(-5.0);
  return std::abs(d.y()[1] - exact) / exact;
}
}  // namespace

TEST_CASE("per-state absolute tolerances: a small state is resolved when its atol fits its magnitude") {
  SolverOptions o;
  o.method = Method::Adams;
  o.rtol = 1e-6;
  o.atol = 1e-6;  // one atol for both: the 1e-6 component is below it, so out of control
  const double scalar = smallComponentError(o);
  o.atol_per_state = {1e-6, 1e-12};  // atol = rtol × each state's magnitude
  const double vector = smallComponentError(o);
  CAPTURE(scalar);
  CAPTURE(vector);
  // The global error of an integration at rtol 1e-6 is some hundred times the local
  // tolerance; under one atol the small state is simply not controlled (order 1 and more).
  CHECK(scalar > 1.0);
  CHECK(vector < 1e-3);
  o.atol_per_state = {1e-6};
  CHECK_THROWS_AS(smallComponentError(o), std::invalid_argument);
}

namespace {
// A stiff damped oscillator x'' = -k·x - c·x' (the leading block, k = 1e4, c = 1e4: λ ≈ -1,
// -9999) beside a non-stiff z' = -z: Newton with the block linear solver over the first two
// states.
struct StiffRun {
  double x, v, z;
  SolverStats stats;
};
StiffRun stiff(LinearSolver ls, std::size_t block) {
  SolverOptions o;
  o.method = Method::Bdf;
  o.iteration = Iteration::Newton;
  o.linear_solver = ls;
  o.precondition_block = block;
  o.rtol = 1e-8;
  o.atol = 1e-12;
  const double k = 1e4, c = 1e4 + 1.0;  // roots of s² + c·s + k: -1 and -1e4
  CvodeDriver d(3, o, [=](double, const double* y, double* f) {
    f[0] = y[1];
    f[1] = -k * y[0] - c * y[1];
    f[2] = -y[2];
    return 0;
  });
  const double y0[3] = {1.0, 0.0, 1.0};
  d.reinit(0.0, y0);
  while (d.t() < 2.0) d.step(2.0);
  return {d.y()[0], d.y()[1], d.y()[2], d.stats()};
}
}  // namespace

TEST_CASE("the block linear solver: a stiff block solved directly, exact solution to the tolerance") {
  // x(t) = A·e^{-t} + B·e^{-1e4·t} with x(0) = 1, x'(0) = 0.
  const double l1 = -1.0, l2 = -1e4;
  const double B = -l1 / (l2 - l1), A = 1.0 - B;
  const double t = 2.0, x = A * std::exp(l1 * t) + B * std::exp(l2 * t), v = A * l1 * std::exp(l1 * t);
  const StiffRun r = stiff(LinearSolver::Block, 2);
  CHECK(std::abs(r.x - x) < 1e-6 * std::abs(x));
  CHECK(std::abs(r.v - v) < 1e-6 * std::abs(v));
  CHECK(std::abs(r.z - std::exp(-t)) < 1e-6 * std::exp(-t));
  // A direct solve: at most one linear solve per Newton iteration (CVODE skips it when the
  // residual is already within tolerance), and fewer steps than the stiff block would allow
  // a fixed-point corrector (h·|λ| < 1: 20,000 steps over 2 s).
  CHECK(r.stats.lin_iters > 0);
  CHECK(r.stats.lin_iters <= r.stats.nonlin_iters);
  CHECK(r.stats.steps < 2000);
  // The same problem with SPGMR and the same block as its preconditioner: the same answer,
  // with more RHS evaluations (SPGMR's J·v products).
  const StiffRun g = stiff(LinearSolver::Spgmr, 2);
  CHECK(std::abs(g.x - r.x) < 1e-6 * std::abs(x));
  CAPTURE(r.stats.rhs_evals);
  CAPTURE(g.stats.rhs_evals);
  CHECK(r.stats.rhs_evals < g.stats.rhs_evals);
  // Without a block the solver cannot be built.
  CHECK_THROWS_AS(stiff(LinearSolver::Block, 0), std::invalid_argument);
}
