#pragma once
// A root of a scalar function in a bracket, by Brent's method (R. P. Brent, Algorithms for
// Minimization without Derivatives, 1973, ch. 4; the form of Press et al., Numerical Recipes,
// §9.3): inverse quadratic interpolation or the secant where they stay inside the bracket and
// shrink it fast enough, bisection otherwise. It keeps a sign change in its bracket, so it
// converges wherever bisection does, in a handful of evaluations for a smooth function instead
// of one per halving (the rest state's natural lengths and fixed points: about 10 against 50).

#include <cmath>
#include <limits>

namespace fetalsim::dynamics {

/// A root of f in [a, b], where fa = f(a) and fb = f(b) have opposite signs or one is 0: the
/// returned x lies within 2·(2·eps·|x| + tol / 2) of a sign change of f (or f(x) = 0). At most
/// max_evals evaluations of f; then the best estimate so far.
template <class F>
double bracketedRoot(F&& f, double a, double b, double fa, double fb, double tol, int max_evals = 200) {
  if (fa == 0) return a;
  if (fb == 0) return b;
  constexpr double eps = std::numeric_limits<double>::epsilon();
  double c = b, fc = fb, d = b - a, e = d;
  for (int it = 0; it < max_evals; ++it) {
    if ((fb > 0) == (fc > 0)) {  // keep the sign change between b and c
      c = a;
      fc = fa;
      d = e = b - a;
    }
    if (std::abs(fc) < std::abs(fb)) {  // b is the best estimate
      a = b, b = c, c = a;
      fa = fb, fb = fc, fc = fa;
    }
    const double tol1 = 2 * eps * std::abs(b) + 0.5 * tol;
    const double xm = 0.5 * (c - b);
    if (std::abs(xm) <= tol1 || fb == 0) return b;
    if (std::abs(e) >= tol1 && std::abs(fa) > std::abs(fb)) {
      const double s = fb / fa;
      double p, q;
      if (a == c) {  // secant
        p = 2 * xm * s;
        q = 1 - s;
      } else {  // inverse quadratic interpolation
        const double qa = fa / fc, r = fb / fc;
        p = s * (2 * xm * qa * (qa - r) - (b - a) * (r - 1));
        q = (qa - 1) * (r - 1) * (s - 1);
      }
      if (p > 0) q = -q;
      p = std::abs(p);
      if (2 * p < std::min(3 * xm * q - std::abs(tol1 * q), std::abs(e * q))) {
        e = d;
        d = p / q;
      } else {
        d = e = xm;
      }
    } else {
      d = e = xm;
    }
    a = b;
    fa = fb;
    b += std::abs(d) > tol1 ? d : (xm > 0 ? tol1 : -tol1);
    fb = f(b);
  }
  return b;
}

}  // namespace fetalsim::dynamics
