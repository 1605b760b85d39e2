// The benchmark chain (scenarios/example_mjcf_chain.toml on models/examples/chain.xml) run the way
// bench/chain_vs_mujoco.sh runs it: fetalsim through the scenario compiler, MuJoCo 2.2.2's RK4
// with contact and constraints disabled. The two must integrate the same ODE for the benchmark's
// end-point errors to mean anything.
#include <doctest/doctest.h>
#include <mujoco/mujoco.h>

#include <Eigen/Core>
#include <cmath>
#include <string>

#include "dynamics/memory_sink.h"
#include "dynamics/simulation.h"
#include "scenarios/models.h"

using namespace fetalsim;

#if !defined(FETALSIM_MODEL_DIR) || !defined(FETALSIM_SCENARIO_DIR)
#error "FETALSIM_MODEL_DIR (models) and FETALSIM_SCENARIO_DIR (scenarios) must be defined"
#endif

namespace {

constexpr double kHorizon = 0.5;

Eigen::Vector3d fetalsimEnd(double rtol) {
  auto sc = scenarios::Scenario::fromFile(FETALSIM_SCENARIO_DIR "/example_mjcf_chain.toml");
  sc.setValue("run.duration", kHorizon, "test");
  sc.setValue("output.checkpoint_interval", 0.0, "test");
  sc.setValue("solver.rtol", rtol, "test");
  sc.setValue("solver.atol", rtol * 1e-2, "test");
  auto cm = scenarios::compile(sc);
  // Only the multibody: no skin, wall or fluid stage (fluid.density = 0 in the scenario).
  REQUIRE(cm.engine->numBlocks() == 0);
  const std::size_t g = cm.engine->findGroup("sites");
  for (auto& s : cm.settings.sampling) s = {0.0, 0.0};
  cm.settings.sampling[g] = {1.0 / kHorizon, 0.0};
  dynamics::Simulation sim(*cm.engine, cm.settings, cm.seed);
  dynamics::MemorySink sink(cm.engine->outputGroups());
  sim.start();
  sim.run(sink, "");
  REQUIRE(sink.times(g).size() == 2);
  REQUIRE(sink.times(g).back() == doctest::Approx(kHorizon).epsilon(1e-14));
  REQUIRE(cm.engine->outputGroups()[g].columns[0] == "end.px");
  return {sink.at(g, 1, 0), sink.at(g, 1, 1), sink.at(g, 1, 2)};
}

Eigen::Vector3d mujocoEnd(long steps) {
  char err[1000] = "";
  mjModel* m = mj_loadXML(FETALSIM_MODEL_DIR "/examples/chain.xml", nullptr, err, sizeof err);
  REQUIRE_MESSAGE(m, err);
  m->opt.integrator = mjINT_RK4;
  m->opt.disableflags |= mjDSBL_CONTACT | mjDSBL_CONSTRAINT;
  m->opt.timestep = kHorizon / steps;
  mjData* d = mj_makeData(m);
  mj_resetDataKeyframe(m, d, 0);
  mj_normalizeQuat(m, d->qpos);
  for (long i = 0; i < steps; ++i) mj_step(m, d);
  mj_kinematics(m, d);
  const int s = mj_name2id(m, mjOBJ_SITE, "end");
  REQUIRE(s >= 0);
  CHECK(d->time == doctest::Approx(kHorizon).epsilon(1e-12));
  const Eigen::Vector3d p(d->site_xpos[3 * s], d->site_xpos[3 * s + 1], d->site_xpos[3 * s + 2]);
  mj_deleteData(d);
  mj_deleteModel(m);
  return p;
}

}  // namespace

TEST_CASE("the benchmark chain: fetalsim and MuJoCo RK4 reach the same end point") {
  const Eigen::Vector3d f = fetalsimEnd(1e-11), f2 = fetalsimEnd(1e-12);
  const Eigen::Vector3d h = mujocoEnd(50000), h2 = mujocoEnd(100000);  // dt 1e-5, 5e-6
  // MuJoCo's RK4 is second order on ball joints (docs/mjcf.md): Richardson for order 2.
  const Eigen::Vector3d ext = h2 + (h2 - h) / 3.0;
  const double d_mj = (h - h2).norm(), d_fs = (f - f2).norm(), d = (f2 - ext).norm();
  MESSAGE("MuJoCo dt 1e-5 vs 5e-6: " << d_mj << " m; fetalsim rtol 1e-11 vs 1e-12: " << d_fs
                                     << " m; fetalsim 1e-12 vs MuJoCo extrapolated: " << d << " m");
  // The end site moves about a metre per second: a modelling difference (inertia, gravity, the
  // keyframe's speeds, the site) would show at 1e-3 m or more.
  CHECK((f2 - h2).norm() > 0);
  // MuJoCo's own error at dt 5e-6 is about d_mj/3 (order 2); extrapolation removes that term,
  // and fetalsim at rtol 1e-12 is within d_fs of its limit. Measured: d = 8.9e-13 m, d_mj =
  // 5.0e-10 m, d_fs = 6.5e-12 m. The engines must agree far closer than MuJoCo's finest step
  // agrees with its own limit (1/20 of d_mj), and 1000x below the benchmark's finest error level.
  CHECK(d < 0.05 * d_mj);
  CHECK(d < 1e-10);
  // The order-2 convergence itself (the Richardson step assumes it): the error ratio of two
  // halvings is 4 for order 2, 16 for order 4.
  const Eigen::Vector3d h4 = mujocoEnd(25000);  // dt 2e-5
  const double ratio = (h4 - h).norm() / d_mj;
  MESSAGE("MuJoCo error ratio of dt 2e-5 -> 1e-5 -> 5e-6: " << ratio);
  CHECK(ratio > 3.5);
  CHECK(ratio < 4.5);
}
