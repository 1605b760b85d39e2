// One body written two ways: the passive chain of models/validation/chain_free.toml and its MJCF
// transcription models/examples/chain.xml (same masses, inertias, initial rotations and spins,
// MuJoCo's conventions for the key's qvel) build the same initial state and run the same
// trajectory of the end site.
#include <doctest/doctest.h>

#include <cmath>

#include "dynamics/memory_sink.h"
#include "dynamics/simulation.h"
#include "scenarios/models.h"

using namespace fetalsim;

namespace {
struct EndSite {
  std::vector<double> y0;
  std::vector<std::array<double, 3>> p;
};
EndSite run(const std::string& file) {
  auto sc = scenarios::Scenario::fromString("[model]\nfile = \"" + file + "\"\n", "test");
  for (const char* s : {"run.duration=1", "solver.rtol=1e-11", "solver.atol=1e-13", "output.checkpoint_interval=0",
                        "output.sites.rate=100", "fluid.density=0"})
    sc.set(s);
  auto cm = scenarios::compile(sc);
  EndSite e;
  std::mt19937_64 rng(1);
  e.y0.resize(cm.engine->stateSize());
  cm.engine->initialState(rng, e.y0.data());
  dynamics::Simulation sim(*cm.engine, cm.settings, cm.seed);
  dynamics::MemorySink sink(cm.engine->outputGroups());
  sim.start();
  sim.run(sink, "");
  std::size_t g = 0;
  while (cm.engine->outputGroups()[g].name != "sites") ++g;
  for (std::size_t r = 0; r < sink.times(g).size(); ++r) e.p.push_back({sink.at(g, r, 0), sink.at(g, r, 1), sink.at(g, r, 2)});
  return e;
}
}  // namespace

TEST_CASE("the chain as a model file and as MJCF: the same initial state and end-site trajectory") {
  const std::string dir = FETALSIM_MODEL_DIR;
  const EndSite a = run(dir + "/validation/chain_free.toml"), b = run(dir + "/examples/chain.xml");
  REQUIRE(a.y0.size() == b.y0.size());
  // q and u from two transcriptions of the same numbers (repr-exact quaternions, qvel through
  // R_FMᵀ): equal to rounding.
  for (std::size_t i = 0; i < a.y0.size(); ++i) CHECK(a.y0[i] == doctest::Approx(b.y0[i]).epsilon(1e-13).scale(1.0));
  REQUIRE(a.p.size() == 101);
  REQUIRE(b.p.size() == 101);
  // Over 1 s at rtol 1e-11 the two runs stay within 1e-9 m (measured 8.3e-12 m: the start
  // differs by rounding only, and both runs take the same path through the solver).
  double worst = 0;
  for (std::size_t r = 0; r < a.p.size(); ++r)
    for (int k = 0; k < 3; ++k) worst = std::max(worst, std::abs(a.p[r][k] - b.p[r][k]));
  CHECK(worst < 1e-9);
}
