// Circuit wiring of one unit and covariance learning (MODEL.md §5.3, §6).
#include <doctest/doctest.h>

#include <cmath>
#include <stdexcept>
#include <vector>

#include "neuro/covariance_learning.h"
#include "neuro/spinal_circuit.h"

using namespace fetalsim::neuro;

TEST_CASE("spinal circuit: a unit's inputs are its gains times its reads, clipped") {
  CircuitGains g;
  UnitReads r;
  r.ia = 2.0;
  r.ib = 0.1;
  r.y_s0 = 0.3;
  r.y_no = 0.2;
  r.tactile_alpha = 1.5;
  r.tactile_no = -0.7;
  const double alpha[2] = {0.0, 0.0};
  const UnitInputs in = unitInputs(g, r, alpha);
  CHECK(in.alpha == doctest::Approx(0.2 + 0.04 * 2.0 - 1.0 * 0.1 + 0.1 * 1.5));
  CHECK(in.y_alpha == doctest::Approx(clip01(SpinalFilter::d * in.alpha)));
  CHECK(in.gamma == doctest::Approx(0.5 * in.y_alpha));
  CHECK(in.s0 == 0.5);  // 0.25·2
  CHECK(in.tactile == -0.7);
  CHECK(in.muscle == doctest::Approx(-40.0 * 0.3 + 20.0));
  r.ib = 5.0;  // strong Ib inhibition clips α's input at 0
  CHECK(unitInputs(g, r, alpha).alpha == 0.0);
  const double W_a[3] = {1, 2, 3}, W_n[3] = {-1, 0, 1}, x[3] = {0.5, 0.25, 1}, yin[3] = {1, 2, 4};
  double sa, sn;
  tactileSums(W_a, W_n, x, yin, 3, &sa, &sn);
  CHECK(sa == 4.0);
  CHECK(sn == 3.0);
}

TEST_CASE("covariance learning: the step is η·Δt·(y − ȳ)(x − x̄)ᵀ, rows stay at unit norm") {
  for (bool exponential : {false, true}) {
    INFO("exponential " << exponential);
    CovarianceLearningParams p;
    p.eta = 0.5;
    p.interval = 0.1;
    p.window = 0.3;
    p.exponential_mean = exponential;
    CovarianceLearning L(p, 1, 1, 2);  // one 1 × 2 matrix; samples [y, x0, x1]
    CHECK(L.sampleSize() == 3);
    CHECK(L.windowSamples() == 3);
    CHECK(L.stateSize() == (exponential ? 5u : 14u));
    std::vector<double> st(L.stateSize(), 0.0);
    double W[2] = {0.6, 0.8};
    const double s0[3] = {1.0, 0.0, 2.0};
    L.update(s0, W, st.data());  // first sample: means only, no step
    CHECK(W[0] == 0.6);
    CHECK(W[1] == 0.8);
    const double s1[3] = {3.0, 1.0, 2.0};  // y − ȳ = 2, x − x̄ = (1, 0)
    L.update(s1, W, st.data());
    const double w0 = 0.6 + 0.5 * 0.1 * 2.0 * 1.0, w1 = 0.8, norm = std::hypot(w0, w1);
    CHECK(W[0] == doctest::Approx(w0 / norm).epsilon(1e-14));
    CHECK(W[1] == doctest::Approx(w1 / norm).epsilon(1e-14));
    CHECK(std::hypot(W[0], W[1]) == doctest::Approx(1.0).epsilon(1e-15));
  }
  // The boxcar forgets: after N samples of a constant sample, its means are that sample and
  // the step is zero.
  CovarianceLearningParams p;
  p.interval = 0.1;
  p.window = 0.2;
  CovarianceLearning L(p, 1, 1, 1);
  std::vector<double> st(L.stateSize(), 0.0);
  double W[1] = {1.0};
  const double a[2] = {5.0, 7.0}, b[2] = {1.0, 1.0};
  L.update(a, W, st.data());
  L.update(b, W, st.data());
  L.update(b, W, st.data());
  CHECK(st[2] == 2.0);  // sums of y over the last two samples
  CHECK(st[3] == 2.0);
  CHECK_THROWS_AS(CovarianceLearning(CovarianceLearningParams{0.1, 0.05, 0.1, false}, 1, 1, 1), std::invalid_argument);
}
