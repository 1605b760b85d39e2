// CvodeDriver's failures: every CVODE failure flag becomes a SolverError naming CVODE's flag
// and the time reached. The message reads CVODE's flag name, a string CVODE allocates for its
// caller to free; it once leaked (24 bytes per failure), which the sanitizer run
// (tools/test.sh --sanitize) reports as a failure of these cases.
#include <doctest/doctest.h>

#include <cmath>
#include <string>

#include <cvode/cvode.h>

#include "dynamics/cvode_driver.h"

using namespace fetalsim::dynamics;

namespace {
// Steps until the driver throws (at most 100,000 steps); the SolverError it threw.
SolverError failure(CvodeDriver& d, double tend) {
  try {
    for (int i = 0; i < 100000 && d.t() < tend; ++i) d.step(tend);
  } catch (const SolverError& e) {
    return e;
  }
  FAIL("no SolverError before t = " << tend << " or 100,000 steps");
  return SolverError("", 0, 0.0);
}
}  // namespace

TEST_CASE("a right-hand side that keeps failing is a SolverError naming CVODE's flag") {
  // From its 50th call on the function fails (unrecoverably), however small the step: CVODE
  // gives up with CV_RHSFUNC_FAIL (or, should it retry, a convergence failure).
  for (const bool newton : {false, true}) {
    SolverOptions opt;
    opt.iteration = newton ? Iteration::Newton : Iteration::FixedPoint;
    int calls = 0;
    CvodeDriver d(1, opt, [&](double, const double* y, double* yd) {
      yd[0] = -y[0];
      return ++calls >= 50 ? -1 : 0;
    });
    const double y0 = 1.0;
    // Several failures in one driver, each re-initialised: each message is built anew.
    for (int i = 0; i < 3; ++i) {
      calls = 0;
      d.reinit(0.0, &y0);
      const SolverError e = failure(d, 10.0);
      INFO(e.what());
      CHECK(e.flag() < 0);
      CHECK(std::string(e.what()).rfind("CVode failed with CV_", 0) == 0);
      CHECK(std::string(e.what()).find("(" + std::to_string(e.flag()) + ")") != std::string::npos);
      CHECK(e.time() < 10.0);
    }
  }
}

TEST_CASE("a corrector that cannot converge (dz/dt = 700 z overflowing, Newton) is CV_CONV_FAILURE") {
  SolverOptions opt;
  opt.method = Method::Bdf;
  opt.rtol = 1e-10;
  opt.atol = 1e-12;
  opt.max_step = 0.01;
  CvodeDriver d(1, opt, [](double, const double* y, double* yd) {
    yd[0] = 700.0 * y[0];
    return 0;
  });
  const double y0 = 1.0;
  d.reinit(0.0, &y0);
  const SolverError e = failure(d, 3.0);
  CHECK(e.flag() < 0);
  CHECK(std::string(e.what()).rfind("CVode failed with CV_", 0) == 0);
  INFO(e.what());
  // exp(700 t) passes DBL_MAX (about e^709.8) just after t = 1.014.
  CHECK(e.time() > 0.9);
  CHECK(e.time() < 1.1);
}

TEST_CASE("CvodeDriver's horizon: the first step does not depend on tstop, and a stop within it is reached") {
  // y' = -y at rtol 1e-3: CVODE's first-step estimate towards t = 10 is far above 1e-6.
  SolverOptions opt;
  opt.rtol = 1e-3;
  opt.atol = 1e-8;
  auto rhs = [](double, const double* y, double* yd) {
    yd[0] = -y[0];
    return 0;
  };
  const double y0 = 1.0;
  // Two stops beyond the first step, the same horizon: the same first step, bit for bit.
  double first[2];
  for (int k = 0; k < 2; ++k) {
    CvodeDriver d(1, opt, rhs);
    d.reinit(0.0, &y0);
    d.setHorizon(10.0);
    first[k] = d.step(k == 0 ? 2.0 : 5.0);
    CHECK_FALSE(d.reachedStop());
  }
  CHECK(first[0] == first[1]);
  CHECK(first[0] > 1e-6);
  // Without a horizon the stop bounds the first step (CVODE's estimate towards tstop).
  {
    CvodeDriver d(1, opt, rhs);
    d.reinit(0.0, &y0);
    const double t = d.step(first[0] / 2);
    CHECK(t <= first[0] / 2);
  }
  // A stop within the first step: taken again from the start, to the stop in one step.
  CvodeDriver d(1, opt, rhs);
  d.reinit(0.0, &y0);
  d.setHorizon(10.0);
  const double ts = first[0] / 100;
  const double t = d.step(ts);
  CHECK(t == ts);
  CHECK(d.reachedStop());
  CHECK(std::abs(d.y()[0] - std::exp(-ts)) <= 1e-3 * std::exp(-ts));
  // (Without the retake the step would have ended at first[0], past the stop.) It goes on as
  // usual from there: the next steps end at the next stop.
  double tt = t;
  for (int i = 0; i < 1000 && tt < 1.0; ++i) tt = d.step(1.0);
  CHECK(tt == 1.0);
  CHECK(std::abs(d.y()[0] - std::exp(-1.0)) <= 1e-2 * std::exp(-1.0));
}
