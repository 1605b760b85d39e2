// fetalsim's side of the passive-chain comparison with MuJoCo (prints figures; not a test):
// compiles a scenario (default scenarios/example_mjcf_chain.toml, the chain of
// models/examples/chain.xml) with --set overrides, runs it to the horizon T with only the
// sites group sampled, at T alone (every other output group off, no checkpoints), and prints
// the end site's position at T, the wall time and the thread's CPU time of Simulation::run
// (each the minimum over repeats) and CVODE's steps and RHS evaluations. bench/bench_mujoco_chain.cc is MuJoCo's side;
// bench/chain_vs_mujoco.sh runs both.
//
// usage: bench_chain_speed [scenario.toml] [--horizon T] [--repeats N] [--site end]
//                          [--label NAME] [--set key=value]...
// Output: one line  fetalsim label=... px=... py=... pz=... wall=... cpu=... steps=... rhs=... ...
#include <time.h>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <limits>
#include <string>
#include <vector>

#include "dynamics/memory_sink.h"
#include "dynamics/simulation.h"
#include "scenarios/models.h"

using namespace fetalsim;
using Clock = std::chrono::steady_clock;

namespace {

double cpuSeconds() {  // this thread's CPU time: less sensitive than wall time to a loaded machine
  timespec ts{};
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
  return static_cast<double>(ts.tv_sec) + 1e-9 * static_cast<double>(ts.tv_nsec);
}

double positive(const std::string& key, const std::string& text) {
  char* end = nullptr;
  const double v = std::strtod(text.c_str(), &end);
  if (text.empty() || *end != '\0' || !std::isfinite(v) || v <= 0)
    throw scenarios::InputError(key + ": '" + text + "' is not a positive number");
  return v;
}

}  // namespace

int main(int argc, char** argv) try {
  std::string scenario = FETALSIM_SCENARIO_DIR "/example_mjcf_chain.toml", site = "end", label = "fetalsim";
  double horizon = 2.0;
  int repeats = 3;
  std::vector<std::string> sets;
  bool have_scenario = false;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    auto value = [&]() -> std::string {
      if (i + 1 >= argc) throw scenarios::InputError(a + ": needs a value");
      return argv[++i];
    };
    if (a == "--set") {
      sets.push_back(value());
    } else if (a == "--horizon") {
      horizon = positive(a, value());
    } else if (a == "--repeats") {
      const std::string v = value();
      const double r = positive(a, v);
      if (r != std::floor(r) || r > 1000) throw scenarios::InputError("--repeats: '" + v + "' is not a whole number in 1..1000");
      repeats = static_cast<int>(r);
    } else if (a == "--site") {
      site = value();
    } else if (a == "--label") {
      label = value();
    } else if (!a.empty() && a[0] != '-' && !have_scenario) {
      scenario = a;
      have_scenario = true;
    } else {
      throw scenarios::InputError("unknown argument '" + a + "'");
    }
  }

  scenarios::Scenario sc = scenarios::Scenario::fromFile(scenario);
  sc.setValue("run.duration", horizon, "--horizon");
  sc.setValue("output.checkpoint_interval", 0.0, "bench");
  for (const auto& s : sets) sc.set(s);
  scenarios::CompiledModel cm = scenarios::compile(sc);
  const dynamics::Engine& e = *cm.engine;

  // Only the sites, only at T: every other group off; the sites at rate 1/T give the samples at
  // 0 and T (checked below).
  const std::size_t g = e.findGroup("sites");
  for (auto& s : cm.settings.sampling) s = {0.0, 0.0};
  cm.settings.sampling[g] = {1.0 / horizon, 0.0};
  const auto& cols = e.outputGroups()[g].columns;
  std::size_t col = cols.size();
  for (std::size_t c = 0; c < cols.size(); ++c)
    if (cols[c] == site + ".px") col = c;
  if (col == cols.size()) throw scenarios::InputError("--site: '" + site + "': the model has no such site");

  double best = std::numeric_limits<double>::infinity(), best_cpu = best;
  double p[3] = {0, 0, 0};
  dynamics::SolverStats st;
  for (int r = 0; r < repeats; ++r) {
    dynamics::Simulation sim(e, cm.settings, cm.seed);
    dynamics::MemorySink sink(e.outputGroups());
    sim.start();
    const auto t0 = Clock::now();
    const double cpu0 = cpuSeconds();
    sim.run(sink, "");
    best_cpu = std::min(best_cpu, cpuSeconds() - cpu0);
    best = std::min(best, std::chrono::duration<double>(Clock::now() - t0).count());
    const auto& times = sink.times(g);
    if (times.empty() || std::abs(times.back() - horizon) > 1e-12 * horizon || std::abs(sim.t() - horizon) > 1e-12 * horizon) {
      std::fprintf(stderr, "bench_chain_speed: no sample at the horizon (last at %.17g, run ended at %.17g)\n",
                   times.empty() ? -1.0 : times.back(), sim.t());
      return 1;
    }
    for (int c = 0; c < 3; ++c) p[c] = sink.at(g, times.size() - 1, col + c);
    st = sim.stats();
  }
  std::printf("# %s; %zu states, %zu blocks; horizon %g s, min of %d repeats\n", cm.description.c_str(), e.stateSize(),
              e.numBlocks(), horizon, repeats);
  std::printf("fetalsim label=%s px=%.17g py=%.17g pz=%.17g wall=%.6g cpu=%.6g steps=%ld rhs=%ld error_test_fails=%ld "
              "nonlin_iters=%ld jac_evals=%ld\n",
              label.c_str(), p[0], p[1], p[2], best, best_cpu, st.steps, st.rhs_evals, st.error_test_fails, st.nonlin_iters,
              st.jac_evals);
  return 0;
} catch (const scenarios::InputError& ex) {
  std::fprintf(stderr, "bench_chain_speed: %s\n", ex.what());
  return 2;
} catch (const std::exception& ex) {
  std::fprintf(stderr, "bench_chain_speed: %s\n", ex.what());
  return 1;
}
