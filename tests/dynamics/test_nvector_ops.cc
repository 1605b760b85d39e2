// The optimised serial vector kernels (dynamics/nvector_ops.h) round exactly as SUNDIALS' own:
// every operation, on seeded random data with zeros, negative values and the special
// coefficients that select SUNDIALS' special cases (±1, a = b, a = -b), and in place, gives
// results equal bit for bit to those of a vector with the library's ops table.
#include <doctest/doctest.h>

#include <cstring>
#include <random>
#include <vector>

#include <nvector/nvector_serial.h>
#include <sundials/sundials_context.h>

#include "dynamics/nvector_ops.h"

namespace {

constexpr sunindextype kN = 203;  // odd, so that vectorised loops have a remainder

struct Pair {  // the same values in a library-ops vector and an optimised-ops vector
  N_Vector lib, opt;
};

class Fixture {
 public:
  Fixture() {
    SUNContext_Create(nullptr, &ctx_);
    rng_.seed(20261213);
  }
  ~Fixture() {
    for (auto& p : pairs_) {
      N_VDestroy(p.lib);
      N_VDestroy(p.opt);
    }
    SUNContext_Free(&ctx_);
  }
  // Random values in [-2, 2] with about one in eight set to zero.
  Pair make(bool positive = false) {
    Pair p{N_VNew_Serial(kN, ctx_), N_VNew_Serial(kN, ctx_)};
    fetalsim::dynamics::installOptimisedSerialOps(p.opt);
    std::uniform_real_distribution<double> u(positive ? 0.1 : -2.0, 2.0);
    std::uniform_int_distribution<int> zero(0, 7);
    double* a = N_VGetArrayPointer(p.lib);
    for (sunindextype i = 0; i < kN; ++i) a[i] = (!positive && zero(rng_) == 0) ? 0.0 : u(rng_);
    std::memcpy(N_VGetArrayPointer(p.opt), a, sizeof(double) * kN);
    pairs_.push_back(p);
    return p;
  }
  static bool same(const Pair& p) {
    return std::memcmp(N_VGetArrayPointer(p.lib), N_VGetArrayPointer(p.opt), sizeof(double) * kN) == 0;
  }
  static bool same(double a, double b) { return std::memcmp(&a, &b, sizeof a) == 0; }

 private:
  SUNContext ctx_ = nullptr;
  std::mt19937_64 rng_;
  std::vector<Pair> pairs_;
};

}  // namespace

TEST_CASE("optimised linear sums equal the library's in every special case and in place") {
  Fixture f;
  const double coeffs[] = {1.0, -1.0, 0.37, -2.5, 0.0};
  for (double a : coeffs) {
    for (double b : coeffs) {
      for (int alias = 0; alias < 3; ++alias) {  // z separate, z == x, z == y
        CAPTURE(a);
        CAPTURE(b);
        CAPTURE(alias);
        Pair x = f.make(), y = f.make(), z = f.make();
        Pair& out = alias == 1 ? x : alias == 2 ? y : z;
        N_VLinearSum(a, x.lib, b, y.lib, out.lib);
        N_VLinearSum(a, x.opt, b, y.opt, out.opt);
        CHECK(Fixture::same(out));
      }
    }
  }
  Pair x = f.make(), y = f.make(), z = f.make();  // a == b and a == -b
  N_VLinearSum(0.3, x.lib, 0.3, y.lib, z.lib);
  N_VLinearSum(0.3, x.opt, 0.3, y.opt, z.opt);
  CHECK(Fixture::same(z));
  N_VLinearSum(0.3, x.lib, -0.3, y.lib, z.lib);
  N_VLinearSum(0.3, x.opt, -0.3, y.opt, z.opt);
  CHECK(Fixture::same(z));
}

TEST_CASE("optimised element-wise operations equal the library's") {
  Fixture f;
  for (double c : {1.0, -1.0, 0.7}) {
    Pair x = f.make(), z = f.make();
    N_VScale(c, x.lib, z.lib);
    N_VScale(c, x.opt, z.opt);
    CHECK(Fixture::same(z));
    N_VScale(c, x.lib, x.lib);  // in place
    N_VScale(c, x.opt, x.opt);
    CHECK(Fixture::same(x));
  }
  Pair x = f.make(), y = f.make(true), z = f.make();
  N_VProd(x.lib, y.lib, z.lib);
  N_VProd(x.opt, y.opt, z.opt);
  CHECK(Fixture::same(z));
  N_VDiv(x.lib, y.lib, z.lib);
  N_VDiv(x.opt, y.opt, z.opt);
  CHECK(Fixture::same(z));
  N_VAbs(x.lib, z.lib);
  N_VAbs(x.opt, z.opt);
  CHECK(Fixture::same(z));
  N_VInv(y.lib, z.lib);
  N_VInv(y.opt, z.opt);
  CHECK(Fixture::same(z));
  N_VAddConst(x.lib, 0.3, z.lib);
  N_VAddConst(x.opt, 0.3, z.opt);
  CHECK(Fixture::same(z));
  N_VConst(-1.25, z.lib);
  N_VConst(-1.25, z.opt);
  CHECK(Fixture::same(z));
  N_VCompare(0.5, x.lib, z.lib);
  N_VCompare(0.5, x.opt, z.opt);
  CHECK(Fixture::same(z));
  Pair m = f.make(), t = f.make();
  CHECK(N_VInvTest(x.lib, m.lib) == N_VInvTest(x.opt, m.opt));  // x has zeros
  CHECK(Fixture::same(m));
  Pair c = f.make();  // constraint codes -2..2
  double* cl = N_VGetArrayPointer(c.lib);
  for (sunindextype i = 0; i < kN; ++i) cl[i] = static_cast<double>(static_cast<int>(i % 5) - 2);
  std::memcpy(N_VGetArrayPointer(c.opt), cl, sizeof(double) * kN);
  CHECK(N_VConstrMask(c.lib, x.lib, t.lib) == N_VConstrMask(c.opt, x.opt, t.opt));
  CHECK(Fixture::same(t));
}

TEST_CASE("optimised reductions equal the library's bit for bit") {
  Fixture f;
  Pair x = f.make(), y = f.make(), w = f.make(true), id = f.make();
  CHECK(Fixture::same(N_VDotProd(x.lib, y.lib), N_VDotProd(x.opt, y.opt)));
  CHECK(Fixture::same(N_VMaxNorm(x.lib), N_VMaxNorm(x.opt)));
  CHECK(Fixture::same(N_VWrmsNorm(x.lib, w.lib), N_VWrmsNorm(x.opt, w.opt)));
  CHECK(Fixture::same(N_VWrmsNormMask(x.lib, w.lib, id.lib), N_VWrmsNormMask(x.opt, w.opt, id.opt)));
  CHECK(Fixture::same(N_VMin(x.lib), N_VMin(x.opt)));
  CHECK(Fixture::same(N_VWL2Norm(x.lib, w.lib), N_VWL2Norm(x.opt, w.opt)));
  CHECK(Fixture::same(N_VL1Norm(x.lib), N_VL1Norm(x.opt)));
  CHECK(Fixture::same(N_VMinQuotient(x.lib, y.lib), N_VMinQuotient(x.opt, y.opt)));
  CHECK(Fixture::same(N_VWSqrSumLocal(x.lib, w.lib), N_VWSqrSumLocal(x.opt, w.opt)));
  CHECK(Fixture::same(N_VDotProdLocal(x.lib, y.lib), N_VDotProdLocal(x.opt, y.opt)));
  // The reductions are not trivially equal: a different summation order would differ.
  const double* xd = N_VGetArrayPointer(x.lib);
  const double* yd = N_VGetArrayPointer(y.lib);
  double reversed = 0.0;
  for (sunindextype i = kN - 1; i >= 0; --i) reversed += xd[i] * yd[i];
  CHECK(!Fixture::same(reversed, N_VDotProd(x.lib, y.lib)));
}

TEST_CASE("clones of an optimised vector keep the optimised ops") {
  Fixture f;
  Pair x = f.make();
  N_Vector c = N_VClone(x.opt);
  const bool keeps = c->ops->nvwrmsnorm == x.opt->ops->nvwrmsnorm;
  const bool differs = c->ops->nvwrmsnorm != x.lib->ops->nvwrmsnorm;
  CHECK(keeps);
  CHECK(differs);
  N_VDestroy(c);
}
