// dynamics/root_finding.h: Brent's method against known roots, its bracket's guarantee on
// functions with kinks and jumps, and the evaluations it saves against bisection.
#include <doctest/doctest.h>

#include <algorithm>
#include <cmath>

#include "dynamics/root_finding.h"

using fetalsim::dynamics::bracketedRoot;

namespace {
template <class F>
double rootOf(F f, double a, double b, double tol, int* evals) {
  *evals = 0;
  auto counted = [&](double x) {
    ++*evals;
    return f(x);
  };
  return bracketedRoot(counted, a, b, f(a), f(b), tol);
}
}  // namespace

TEST_CASE("bracketedRoot: smooth roots to the tolerance in far fewer evaluations than bisection") {
  int n = 0;
  // cos x = x: the Dottie number.
  const double x = rootOf([](double v) { return std::cos(v) - v; }, 0.0, 1.0, 1e-15, &n);
  CHECK(std::abs(x - 0.73908513321516064) <= 2e-15);
  CHECK(n <= 8);  // measured 6; bisection to 1e-15 on [0, 1]: 50
  // A root near an end and a steep function: x^9 = 1e-3 on [0, 4].
  const double y = rootOf([](double v) { return std::pow(v, 9) - 1e-3; }, 0.0, 4.0, 1e-14, &n);
  CHECK(std::abs(y - std::pow(1e-3, 1.0 / 9.0)) <= 1e-14);
  CHECK(n <= 20);  // measured 17 (bisection: 49)
  // Either sign order of the bracket.
  const double z = rootOf([](double v) { return 2.0 - v * v; }, 0.0, 2.0, 1e-15, &n);
  CHECK(std::abs(z - std::sqrt(2.0)) <= 2e-15);
}

TEST_CASE("bracketedRoot: a kink, a jump and a root at the bracket's end") {
  int n = 0;
  // A clipped function (the rest state's α is clipped to [0, 1]): a root on the kink's far side.
  const auto clipped = [](double v) { return std::clamp(3.0 * v - 1.0, -0.25, 1.0) - 0.1 * v; };
  const double x = rootOf(clipped, 0.0, 1.0, 1e-14, &n);
  CHECK(std::abs(x - 1.0 / 2.9) <= 1e-14);
  // A jump without a root: the result lies within the tolerance of the sign change.
  const double j = rootOf([](double v) { return v < 0.3 ? -1.0 : 1.0; }, 0.0, 1.0, 1e-12, &n);
  CHECK(std::abs(j - 0.3) <= 1e-12);
  CHECK(n <= 45);  // bisection's count: the secant gains nothing on a jump, and loses little
  // f(a) = 0 or f(b) = 0: that end, without evaluating f.
  CHECK(bracketedRoot([](double) -> double { throw 1; }, 0.55, 1.0, 0.0, 2.0, 1e-15) == 0.55);
  CHECK(bracketedRoot([](double) -> double { throw 1; }, 0.55, 1.0, -2.0, 0.0, 1e-15) == 1.0);
}
