// The integrator study's error measures on made-up states (their values worked out by hand),
// its family table against the schema, and the atol rule of a configuration's scenario.
#include <doctest/doctest.h>

#include <cmath>
#include <string>
#include <vector>

#include "scenarios/integrator_study.h"
#include "scenarios/scenario.h"

using namespace fetalsim::scenarios;
using fetalsim::dynamics::Slice;

TEST_CASE("study: per-block max error and the weighted RMS of a made-up pair of states") {
  const std::vector<double> ref = {1.0, -2.0, 0.0, 4.0, 0.5};
  const std::vector<double> y = {1.1, -2.0, 1e-6, 3.0, 0.5};
  const StateError e = stateError(y, ref, {Slice{0, 2}, Slice{2, 2}, Slice{4, 1}});
  REQUIRE(e.slice_max.size() == 3);
  CHECK(e.slice_max[0] == doctest::Approx(0.1).epsilon(1e-12));
  CHECK(e.slice_max[1] == doctest::Approx(1.0).epsilon(1e-12));
  CHECK(e.slice_max[2] == 0.0);
  // Relative errors (y - ref) / (1e-6 + |ref|): 0.1/(1+1e-6), 0, 1e-6/1e-6 = 1, -1/(4+1e-6), 0.
  const double r0 = 0.1 / (1 + 1e-6), r3 = 1.0 / (4 + 1e-6);
  const double expected = std::sqrt((r0 * r0 + 1.0 + r3 * r3) / 5.0);
  CHECK(e.weighted_rms == doctest::Approx(expected).epsilon(1e-12));
  // A state against itself: no error.
  const StateError z = stateError(ref, ref, {Slice{0, 5}});
  CHECK(z.slice_max[0] == 0.0);
  CHECK(z.weighted_rms == 0.0);
  CHECK_THROWS(stateError({1.0}, ref, {}));
  CHECK_THROWS(stateError(ref, ref, {Slice{3, 3}}));
}

TEST_CASE("study: the largest site distance is the Euclidean norm of the worst site") {
  const std::vector<double> ref = {0, 0, 0, 1, 1, 1};
  const std::vector<double> p = {3e-3, 4e-3, 0, 1, 1, 1 + 1e-3};
  CHECK(maxPointDistance(p, ref) == doctest::Approx(5e-3).epsilon(1e-12));
  CHECK_THROWS(maxPointDistance({1, 2}, {1, 2}));
}

TEST_CASE("study: the CVODE families are in the schema, and atol follows rtol unless given") {
  int available = 0;
  for (const auto& f : methodFamilies()) {
    if (f.name == "adams_fixed_point" || f.name == "bdf_newton_dense" || f.name == "bdf_newton_spgmr" ||
        f.name == "adams_newton_spgmr") {
      CHECK(familyAvailable(f));
      ++available;
    }
  }
  CHECK(available == 4);
  CHECK_FALSE(familyAvailable({"nope", "solver.method=nope", false}));
  CHECK_FALSE(familyAvailable({"nokey", "solver.nokey=1", false}));

  Scenario base;
  StudyOptions opt;
  opt.horizon = 0.25;
  StudyConfig c{"x", "bdf_newton_dense", splitAssignments("solver.method=bdf solver.linear_solver=dense"), 1e-6, 0, 0};
  const Scenario sc = configScenario(base, c, opt);
  CHECK(sc.text("solver.method") == "bdf");
  CHECK(sc.number("solver.rtol") == 1e-6);
  CHECK(sc.number("solver.atol") == doctest::Approx(1e-8).epsilon(1e-12));
  CHECK(sc.number("run.duration") == 0.25);
  CHECK(sc.number("output.checkpoint_interval") == 0.0);
  // A --set solver.atol is left alone.
  opt.sets = {"solver.atol=1e-5"};
  Scenario given = base;
  given.set("solver.atol=1e-5");
  CHECK(configScenario(given, c, opt).number("solver.atol") == 1e-5);
  // So is a configuration's own solver.atol; without one, atol = rtol·1e-2 whatever the file says.
  opt.sets.clear();
  StudyConfig own{"y", "y", splitAssignments("solver.rtol=1e-9 solver.atol=1e-7"), 1e-9, 0, 0};
  CHECK(configScenario(base, own, opt).number("solver.atol") == 1e-7);
  StudyConfig rule{"z", "z", splitAssignments("solver.rtol=1e-9"), 1e-9, 0, 0};
  CHECK(configScenario(given, rule, opt).number("solver.atol") == doctest::Approx(1e-11).epsilon(1e-12));
}

TEST_CASE("study: bad options name the option and the value") {
  Scenario base;
  StudyOptions opt;
  opt.methods = {"adams_newton_spgmr", "no_such_method"};
  try {
    studyConfigs(base, opt, nullptr);
    FAIL("no error");
  } catch (const InputError& e) {
    CHECK(std::string(e.what()).find("unknown method family 'no_such_method'") != std::string::npos);
  }
  opt.methods = {"bdf_newton_dense"};
  opt.configs = {"mine: solver.rtoll=1e-6"};
  try {
    studyConfigs(base, opt, nullptr);
    FAIL("no error");
  } catch (const InputError& e) {
    CHECK(std::string(e.what()).find("solver.rtoll") != std::string::npos);
  }
  opt.configs = {"mine: solver.method=bdf"};
  const auto configs = studyConfigs(base, opt, nullptr);
  // bdf_newton_dense and the user's configuration, each at the five default rtols.
  CHECK(configs.size() == 10);
  CHECK(configs.back().label == "mine_rtol1e-08");
}
