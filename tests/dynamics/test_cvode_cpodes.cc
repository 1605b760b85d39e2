// CVODE (SUNDIALS 6.4, linked statically) and Simbody's bundled CPodes in one executable: the
// symbol clash of DESIGN.md pitfall 2 would break one of them. Both integrate the same passive
// double pendulum with gravity; their final states must agree to the integrators' accuracy.
#include <doctest/doctest.h>

#include <cmath>
#include <random>

#include "dynamics/cvode_driver.h"
#include "dynamics/engine.h"
#include "dynamics/multibody.h"

using namespace fetalsim::dynamics;

namespace {
BodyDescription doublePendulum() {
  BodyDescription b;
  b.gravity = {0, -9.81, 0};
  for (int i = 0; i < 2; ++i) {
    Segment s;
    s.name = "link" + std::to_string(i);
    s.parent = i - 1;
    s.mass = 1.0;
    s.com = {0, -0.25, 0};
    s.inertia = Eigen::Vector3d(0.02, 0.002, 0.02).asDiagonal();
    s.joint = JointType::Pin;
    if (i > 0) s.X_PF.translation() = Eigen::Vector3d(0, -0.5, 0);
    s.initial_angles[0] = i == 0 ? 1.0 : -0.5;
    b.segments.push_back(s);
  }
  return b;
}
}  // namespace

TEST_CASE("CVODE and Simbody's CPodes integrate the same tree to the same state") {
  Engine engine(std::make_unique<Multibody>(doublePendulum()));
  engine.finalize();
  std::mt19937_64 rng(1);
  std::vector<double> y(engine.stateSize());
  engine.initialState(rng, y.data());
  Workspace ws = engine.makeWorkspace();
  DelayBank none = engine.makeDelayBank(0.01);
  SolverOptions opt;
  opt.method = Method::Bdf;
  opt.rtol = 1e-10;
  opt.atol = 1e-12;
  CvodeDriver cvode(y.size(), opt, [&](double t, const double* yy, double* yd) {
    engine.evaluate(t, yy, none, nullptr, ws, yd);
    return 0;
  });
  cvode.reinit(0.0, y.data());
  while (cvode.t() < 2.0) cvode.step(2.0);
  CHECK(cvode.reachedStop());
  const std::vector<double> q_cpodes = engine.multibody().integrateWithCPodes(2.0, 1e-10);
  REQUIRE(q_cpodes.size() == 2);
  for (int i = 0; i < 2; ++i) CHECK(cvode.y()[i] == doctest::Approx(q_cpodes[i]).epsilon(1e-6));
  CHECK(cvode.stats().steps > 10);
  // A real motion happened (not a resting state).
  CHECK(std::abs(cvode.y()[0] - 1.0) > 0.1);
}
