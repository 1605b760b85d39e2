// Which states limit the step size? Runs a scenario and counts, after each accepted step, the
// component with the largest weighted local error estimate; prints the top components by
// block and name, and the distribution of step sizes. An integrator-study tool (prints only).
//
// usage: step_diagnosis SCENARIO [duration] [--set key=value]... [--save FILE] [--from FILE]
//
// --save FILE writes the simulation's checkpoint payload at the end; --from FILE starts from
// such a payload (made by the same model, with any solver) and runs on to `duration`: the
// counters and times then cover that part only (a later window of a slow run, measured with
// several solvers from one state).
//
// It also prints the run's solver counters and its CPU time (the thread's; the per-step
// diagnosis itself adds a little).
#include <time.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <iterator>
#include <sstream>
#include <map>
#include <string>

#include "dynamics/memory_sink.h"
#include "dynamics/simulation.h"
#include "scenarios/models.h"

using namespace fetalsim;

int main(int argc, char** argv) {
  if (argc < 2) {
    std::fprintf(stderr, "usage: step_diagnosis SCENARIO [duration] [--set key=value]...\n");
    return 2;
  }
  scenarios::Scenario sc = scenarios::Scenario::fromFile(argv[1]);
  int i = 2;
  if (argc > 2 && argv[2][0] != '-') sc.setValue("run.duration", std::atof(argv[i++]), "argv");
  std::string save, from;
  for (; i + 1 < argc; i += 2) {
    const std::string a = argv[i];
    if (a == "--set") sc.set(argv[i + 1]);
    else if (a == "--save") save = argv[i + 1];
    else if (a == "--from") from = argv[i + 1];
  }
  sc.setValue("output.checkpoint_interval", 0.0, "step_diagnosis");
  scenarios::CompiledModel cm = scenarios::compile(sc);
  const dynamics::Engine& e = *cm.engine;
  const std::vector<std::string> names = e.stateComponentNames();
  dynamics::Simulation sim(e, cm.settings, cm.seed);
  dynamics::MemorySink sink(e.outputGroups());
  dynamics::SolverStats before;
  double t_start = 0;
  if (from.empty()) {
    sim.start();
  } else {
    std::ifstream in(from, std::ios::binary);
    if (!in) {
      std::fprintf(stderr, "step_diagnosis: cannot read %s\n", from.c_str());
      return 2;
    }
    const std::string payload((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
    sim.restore(payload, sink);
    before = sim.stats();
    t_start = sim.t();
    std::printf("from %s at t = %.6g s\n", from.c_str(), t_start);
  }
  std::vector<long> count(e.stateSize(), 0);
  std::map<int, long> hist;  // log2 of step size
  long steps = 0;
  auto cpu = [] {
    timespec ts;
    clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
    return static_cast<double>(ts.tv_sec) + 1e-9 * static_cast<double>(ts.tv_nsec);
  };
  const double cpu0 = cpu();
  sim.run(sink, "", [&](double, double) {
    const std::size_t limiting = sim.stepLimitingComponent();
    if (limiting < count.size()) ++count[limiting];
    const double h = sim.lastStep();
    if (h > 0) ++hist[static_cast<int>(std::floor(std::log2(h)))];
    ++steps;
  });
  const double cpu_s = cpu() - cpu0;
  auto st = sim.stats();
  st.steps -= before.steps;
  st.rhs_evals -= before.rhs_evals;
  st.error_test_fails -= before.error_test_fails;
  st.nonlin_iters -= before.nonlin_iters;
  st.nonlin_conv_fails -= before.nonlin_conv_fails;
  st.lin_iters -= before.lin_iters;
  st.lin_conv_fails -= before.lin_conv_fails;
  st.jac_evals -= before.jac_evals;
  st.reinits -= before.reinits;
  const double span = sim.t() - t_start;
  if (!save.empty()) {
    std::ofstream out(save, std::ios::binary);
    const std::string payload = sim.checkpoint(sink);
    out.write(payload.data(), static_cast<std::streamsize>(payload.size()));
    if (!out) {
      std::fprintf(stderr, "step_diagnosis: cannot write %s\n", save.c_str());
      return 1;
    }
  }
  std::printf("solver: %ld steps, %ld RHS evaluations (%.0f and %.0f per simulated s), error test failures %ld, "
              "iterations %ld, convergence failures %ld, linear iterations %ld, Jacobian evaluations %ld, "
              "restarts %ld; %.2f CPU s (%.1f per simulated s)\n",
              st.steps, st.rhs_evals, st.steps / span, st.rhs_evals / span, st.error_test_fails, st.nonlin_iters,
              st.nonlin_conv_fails, st.lin_iters, st.jac_evals, st.reinits, cpu_s, cpu_s / span);
  std::vector<std::size_t> order(count.size());
  for (std::size_t k = 0; k < order.size(); ++k) order[k] = k;
  std::sort(order.begin(), order.end(), [&](std::size_t a, std::size_t b) { return count[a] > count[b]; });
  std::printf("%ld steps over %.3g s; the components that limited them most often:\n", steps, sim.t() - t_start);
  for (std::size_t k = 0; k < 15 && count[order[k]] > 0; ++k)
    std::printf("  %6.2f %%  %s\n", 100.0 * count[order[k]] / steps, names[order[k]].c_str());
  // By kind (the part of the name after the last '.', or after ':').
  std::map<std::string, long> kinds;
  for (std::size_t k = 0; k < count.size(); ++k) {
    std::string n = names[k];
    const auto dot = n.rfind('.');
    const auto colon = n.find(':');
    std::string kind = n.substr(0, colon) + ":" + (dot == std::string::npos ? n.substr(colon + 1) : n.substr(dot + 1));
    kinds[kind] += count[k];
  }
  std::vector<std::pair<long, std::string>> ks;
  for (auto& [k, c] : kinds) ks.emplace_back(c, k);
  std::sort(ks.rbegin(), ks.rend());
  std::printf("by kind of state:\n");
  for (std::size_t k = 0; k < std::min<std::size_t>(12, ks.size()) && ks[k].first > 0; ++k)
    std::printf("  %6.2f %%  %s\n", 100.0 * ks[k].first / steps, ks[k].second.c_str());
  std::printf("step sizes (log2 bins):\n");
  for (auto& [b, c] : hist) std::printf("  [%.3g, %.3g) s: %ld\n", std::ldexp(1.0, b), std::ldexp(1.0, b + 1), c);
  return 0;
}
