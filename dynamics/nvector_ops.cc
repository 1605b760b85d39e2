#include "dynamics/nvector_ops.h"

#include <cmath>

namespace fetalsim::dynamics {
namespace {

// Element access; the kernels below follow nvector_serial.c (SUNDIALS 6.4.1) operation by
// operation, so that they round exactly as the library's kernels do.
inline sunindextype len(N_Vector v) { return NV_LENGTH_S(v); }
inline double* dat(N_Vector v) { return NV_DATA_S(v); }

void axpy(double a, N_Vector x, N_Vector y) {  // y <- a x + y
  const sunindextype n = len(x);
  const double* xd = dat(x);
  double* yd = dat(y);
  if (a == 1.0) {
    for (sunindextype i = 0; i < n; ++i) yd[i] += xd[i];
  } else if (a == -1.0) {
    for (sunindextype i = 0; i < n; ++i) yd[i] -= xd[i];
  } else {
    for (sunindextype i = 0; i < n; ++i) yd[i] += a * xd[i];
  }
}

void linearSum(double a, N_Vector x, double b, N_Vector y, N_Vector z) {
  if (b == 1.0 && z == y) return axpy(a, x, y);
  if (a == 1.0 && z == x) return axpy(b, y, x);
  const sunindextype n = len(x);
  const double* xd = dat(x);
  const double* yd = dat(y);
  double* zd = dat(z);
  if (a == 1.0 && b == 1.0) {
    for (sunindextype i = 0; i < n; ++i) zd[i] = xd[i] + yd[i];
    return;
  }
  if ((a == 1.0 && b == -1.0) || (a == -1.0 && b == 1.0)) {  // z = v2 - v1
    const bool test = (a == 1.0 && b == -1.0);
    const double* v1 = test ? yd : xd;
    const double* v2 = test ? xd : yd;
    for (sunindextype i = 0; i < n; ++i) zd[i] = v2[i] - v1[i];
    return;
  }
  if (a == 1.0 || b == 1.0) {  // z = c v1 + v2
    const bool test = (a == 1.0);
    const double c = test ? b : a;
    const double* v1 = test ? yd : xd;
    const double* v2 = test ? xd : yd;
    for (sunindextype i = 0; i < n; ++i) zd[i] = (c * v1[i]) + v2[i];
    return;
  }
  if (a == -1.0 || b == -1.0) {  // z = c v1 - v2
    const bool test = (a == -1.0);
    const double c = test ? b : a;
    const double* v1 = test ? yd : xd;
    const double* v2 = test ? xd : yd;
    for (sunindextype i = 0; i < n; ++i) zd[i] = (c * v1[i]) - v2[i];
    return;
  }
  if (a == b) {
    for (sunindextype i = 0; i < n; ++i) zd[i] = a * (xd[i] + yd[i]);
    return;
  }
  if (a == -b) {
    for (sunindextype i = 0; i < n; ++i) zd[i] = a * (xd[i] - yd[i]);
    return;
  }
  for (sunindextype i = 0; i < n; ++i) zd[i] = (a * xd[i]) + (b * yd[i]);
}

void constant(double c, N_Vector z) {
  const sunindextype n = len(z);
  double* zd = dat(z);
  for (sunindextype i = 0; i < n; ++i) zd[i] = c;
}

void prod(N_Vector x, N_Vector y, N_Vector z) {
  const sunindextype n = len(x);
  const double* xd = dat(x);
  const double* yd = dat(y);
  double* zd = dat(z);
  for (sunindextype i = 0; i < n; ++i) zd[i] = xd[i] * yd[i];
}

void div(N_Vector x, N_Vector y, N_Vector z) {
  const sunindextype n = len(x);
  const double* xd = dat(x);
  const double* yd = dat(y);
  double* zd = dat(z);
  for (sunindextype i = 0; i < n; ++i) zd[i] = xd[i] / yd[i];
}

void scale(double c, N_Vector x, N_Vector z) {
  const sunindextype n = len(x);
  const double* xd = dat(x);
  double* zd = dat(z);
  if (z == x) {
    for (sunindextype i = 0; i < n; ++i) zd[i] *= c;
  } else if (c == 1.0) {
    for (sunindextype i = 0; i < n; ++i) zd[i] = xd[i];
  } else if (c == -1.0) {
    for (sunindextype i = 0; i < n; ++i) zd[i] = -xd[i];
  } else {
    for (sunindextype i = 0; i < n; ++i) zd[i] = c * xd[i];
  }
}

void absolute(N_Vector x, N_Vector z) {
  const sunindextype n = len(x);
  const double* xd = dat(x);
  double* zd = dat(z);
  for (sunindextype i = 0; i < n; ++i) zd[i] = std::fabs(xd[i]);
}

void inverse(N_Vector x, N_Vector z) {
  const sunindextype n = len(x);
  const double* xd = dat(x);
  double* zd = dat(z);
  for (sunindextype i = 0; i < n; ++i) zd[i] = 1.0 / xd[i];
}

void addConst(N_Vector x, double b, N_Vector z) {
  const sunindextype n = len(x);
  const double* xd = dat(x);
  double* zd = dat(z);
  for (sunindextype i = 0; i < n; ++i) zd[i] = xd[i] + b;
}

double dotProd(N_Vector x, N_Vector y) {
  const sunindextype n = len(x);
  const double* xd = dat(x);
  const double* yd = dat(y);
  double sum = 0.0;
  for (sunindextype i = 0; i < n; ++i) sum += xd[i] * yd[i];
  return sum;
}

double maxNorm(N_Vector x) {
  const sunindextype n = len(x);
  const double* xd = dat(x);
  double max = 0.0;
  for (sunindextype i = 0; i < n; ++i)
    if (std::fabs(xd[i]) > max) max = std::fabs(xd[i]);
  return max;
}

double wSqrSum(N_Vector x, N_Vector w) {
  const sunindextype n = len(x);
  const double* xd = dat(x);
  const double* wd = dat(w);
  double sum = 0.0;
  for (sunindextype i = 0; i < n; ++i) {
    const double p = xd[i] * wd[i];
    sum += p * p;
  }
  return sum;
}

double wSqrSumMask(N_Vector x, N_Vector w, N_Vector id) {
  const sunindextype n = len(x);
  const double* xd = dat(x);
  const double* wd = dat(w);
  const double* idd = dat(id);
  double sum = 0.0;
  for (sunindextype i = 0; i < n; ++i) {
    if (idd[i] > 0.0) {
      const double p = xd[i] * wd[i];
      sum += p * p;
    }
  }
  return sum;
}

double wrmsNorm(N_Vector x, N_Vector w) { return std::sqrt(wSqrSum(x, w) / len(x)); }

double wrmsNormMask(N_Vector x, N_Vector w, N_Vector id) {
  return std::sqrt(wSqrSumMask(x, w, id) / len(x));
}

double minimum(N_Vector x) {
  const sunindextype n = len(x);
  const double* xd = dat(x);
  double min = xd[0];
  for (sunindextype i = 1; i < n; ++i)
    if (xd[i] < min) min = xd[i];
  return min;
}

double wl2Norm(N_Vector x, N_Vector w) { return std::sqrt(wSqrSum(x, w)); }

double l1Norm(N_Vector x) {
  const sunindextype n = len(x);
  const double* xd = dat(x);
  double sum = 0.0;
  for (sunindextype i = 0; i < n; ++i) sum += std::fabs(xd[i]);
  return sum;
}

void compare(double c, N_Vector x, N_Vector z) {
  const sunindextype n = len(x);
  const double* xd = dat(x);
  double* zd = dat(z);
  for (sunindextype i = 0; i < n; ++i) zd[i] = (std::fabs(xd[i]) >= c) ? 1.0 : 0.0;
}

sunbooleantype invTest(N_Vector x, N_Vector z) {
  const sunindextype n = len(x);
  const double* xd = dat(x);
  double* zd = dat(z);
  sunbooleantype noZero = SUNTRUE;
  for (sunindextype i = 0; i < n; ++i) {
    if (xd[i] == 0.0)
      noZero = SUNFALSE;
    else
      zd[i] = 1.0 / xd[i];
  }
  return noZero;
}

sunbooleantype constrMask(N_Vector c, N_Vector x, N_Vector m) {
  const sunindextype n = len(x);
  const double* cd = dat(c);
  const double* xd = dat(x);
  double* md = dat(m);
  bool violated = false;
  for (sunindextype i = 0; i < n; ++i) {
    md[i] = 0.0;
    if (cd[i] == 0.0) continue;
    if ((std::fabs(cd[i]) > 1.5 && xd[i] * cd[i] <= 0.0) ||
        (std::fabs(cd[i]) > 0.5 && xd[i] * cd[i] < 0.0)) {
      md[i] = 1.0;
      violated = true;
    }
  }
  return violated ? SUNFALSE : SUNTRUE;
}

double minQuotient(N_Vector num, N_Vector denom) {
  const sunindextype n = len(num);
  const double* nd = dat(num);
  const double* dd = dat(denom);
  bool first = true;
  double min = BIG_REAL;
  for (sunindextype i = 0; i < n; ++i) {
    if (dd[i] == 0.0) continue;
    const double q = nd[i] / dd[i];
    if (first) {
      min = q;
      first = false;
    } else {
      min = (min < q) ? min : q;  // SUNMIN(min, q)
    }
  }
  return min;
}

}  // namespace

void installOptimisedSerialOps(N_Vector v) {
  N_Vector_Ops o = v->ops;
  o->nvlinearsum = linearSum;
  o->nvconst = constant;
  o->nvprod = prod;
  o->nvdiv = div;
  o->nvscale = scale;
  o->nvabs = absolute;
  o->nvinv = inverse;
  o->nvaddconst = addConst;
  o->nvdotprod = dotProd;
  o->nvmaxnorm = maxNorm;
  o->nvwrmsnormmask = wrmsNormMask;
  o->nvwrmsnorm = wrmsNorm;
  o->nvmin = minimum;
  o->nvwl2norm = wl2Norm;
  o->nvl1norm = l1Norm;
  o->nvcompare = compare;
  o->nvinvtest = invTest;
  o->nvconstrmask = constrMask;
  o->nvminquotient = minQuotient;
  o->nvdotprodlocal = dotProd;
  o->nvmaxnormlocal = maxNorm;
  o->nvminlocal = minimum;
  o->nvl1normlocal = l1Norm;
  o->nvinvtestlocal = invTest;
  o->nvconstrmasklocal = constrMask;
  o->nvminquotientlocal = minQuotient;
  o->nvwsqrsumlocal = wSqrSum;
  o->nvwsqrsummasklocal = wSqrSumMask;
}

}  // namespace fetalsim::dynamics
