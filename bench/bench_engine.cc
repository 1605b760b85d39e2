// Engine benchmark (prints figures; not a test): cost of one RHS evaluation, split by stage,
// and of one accepted step, plus steps and RHS evaluations per simulated second and the speed
// of a run, for a scenario (default: the 5-segment ball-joint chain of the validation case)
// at its own solver settings, or at others given with --set (integrator studies).
//
// Times are the thread's CPU time (CLOCK_THREAD_CPUTIME_ID), so that a loaded machine's
// preemptions do not count; the run also prints its wall time.
//
// usage: bench_engine [scenario.toml] [repetitions] [duration] [--set key=value]...
#include <sys/resource.h>
#include <time.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <filesystem>
#include <cstdio>
#include <random>
#include <string>
#include <vector>

#include "dynamics/checkpoint.h"
#include "dynamics/memory_sink.h"
#include "dynamics/simulation.h"
#include "scenarios/models.h"
#include "bench/bench_args.h"

using namespace fetalsim;

namespace {
struct Clock {  // the thread's CPU time, s
  using time_point = double;
  static double now() {
    timespec ts;
    clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
    return static_cast<double>(ts.tv_sec) + 1e-9 * static_cast<double>(ts.tv_nsec);
  }
};
double g_clock_overhead = 0;  // s per Clock::now() pair, subtracted from every interval
double seconds(double a, double b) { return b - a - g_clock_overhead; }
void calibrateClock() {
  const int n = 20000;
  const double a = Clock::now();
  for (int i = 0; i < n; ++i) Clock::now();
  g_clock_overhead = (Clock::now() - a) / n;
}
double wallNow() { return std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch()).count(); }

// A between-step block's sensing at the given times along a uniform motion through the bench's
// state (y + (t − t_ref)·ẏ, a stand-in for a step's interpolant): what the block's advance over
// a step costs, its lengths and rates consistent as in a run.
class MovingStateSense final : public dynamics::StepSense {
 public:
  MovingStateSense(const dynamics::Engine& e, std::size_t block, const double* y, const double* ydot, double t_ref,
                   const double* d, dynamics::Workspace& ws)
      : e_(e), block_(block), y_(y), ydot_(ydot), t_ref_(t_ref), d_(d), ws_(ws), y_t_(e.stateSize()) {}
  const dynamics::EvalContext& at(double t) override {
    if (senses > 0 && t == t_) return ctx_;  // sensed here last (as the engine's step sense)
    t_ = t;
    for (std::size_t k = 0; k < y_t_.size(); ++k) y_t_[k] = y_[k] + (t - t_ref_) * ydot_[k];
    // What Engine::senseBlock does: the kinematics, then the block's sense for its step states.
    if (e_.hasMultibody()) {
      e_.multibody().setPositions(*ws_.mb, t, y_t_.data(), ws_.kinematics);
      e_.multibody().setVelocities(*ws_.mb, y_t_.data() + e_.qSlice().size, ws_.kinematics, ws_.ydot.data());
    }
    ctx_ = e_.context(block_, t, d_, ws_);
    e_.block(block_).senseStepState(ctx_, y_t_.data() + e_.blockSlice(block_).offset);
    ++senses;
    return ctx_;
  }
  const dynamics::EvalContext& readsAt(double t) override {  // the delayed reads held: unchanged
    ctx_ = e_.context(block_, t, d_, ws_);
    return ctx_;
  }
  long senses = 0;

 private:
  const dynamics::Engine& e_;
  std::size_t block_;
  const double* y_;
  const double* ydot_;
  double t_ref_;
  const double* d_;
  dynamics::Workspace& ws_;
  std::vector<double> y_t_;
  dynamics::EvalContext ctx_;
  double t_ = 0;
};
}  // namespace

int main(int argc, char** argv) try {
  const bench::Args args = bench::parseArgs(argc, argv);
  const std::vector<std::string>&positional = args.positional, &sets = args.sets;
  scenarios::Scenario sc = !positional.empty()
                               ? scenarios::Scenario::fromFile(positional[0])
                               : scenarios::Scenario::fromString("[model]\nfile = \"" FETALSIM_MODEL_DIR "/validation/chain.toml\"\n", "bench");
  const int reps = positional.size() > 1 ? std::stoi(positional[1]) : 20000;
  if (positional.size() > 2) sc.setValue("run.duration", std::stod(positional[2]), "argv");
  for (const auto& s : sets) sc.set(s);
  calibrateClock();
  scenarios::CompiledModel cm = scenarios::compile(sc);
  const dynamics::Engine& e = *cm.engine;
  std::printf("model: %s\n", cm.description.c_str());
  for (const auto& s : sets) std::printf("set: %s\n", s.c_str());
  if (e.hasMultibody()) std::printf("bodies: %s\n", e.multibody().summary().c_str());

  // States along a short trajectory, so the evaluations are at realistic configurations.
  dynamics::RunSettings warm_settings = cm.settings;
  warm_settings.duration = std::min(cm.settings.duration, 3.0);
  dynamics::Simulation warm(e, warm_settings, cm.seed);
  dynamics::MemorySink sink(e.outputGroups());
  warm.start();
  warm.run(sink, "");
  std::vector<double> y = warm.y(), ydot(e.stateSize());
  dynamics::Workspace ws = e.makeWorkspace();
  const dynamics::DelayBank& hist = warm.history();

  // Whole RHS.
  auto t0 = Clock::now();
  for (int i = 0; i < reps; ++i) {
    y[0] += 1e-12;  // defeat any caching
    e.evaluate(0.0, y.data(), hist, warm.discrete().data(), ws, ydot.data());
  }
  const double rhs_us = 1e6 * seconds(t0, Clock::now()) / reps;
  std::printf("one RHS evaluation: %.2f us (%d repetitions)\n", rhs_us, reps);

  if (e.hasMultibody()) {
    const dynamics::Multibody& mb = e.multibody();
    const double* q = y.data();
    const double* u = y.data() + e.qSlice().size;
    double* qd = ydot.data();
    double t_pos = 0, t_vel = 0, t_force = 0, t_acc = 0;
    for (int i = 0; i < reps; ++i) {
      y[0] += 1e-12;
      auto a = Clock::now();
      mb.setPositions(*ws.mb, 0.0, q, ws.kinematics);
      auto b = Clock::now();
      mb.setVelocities(*ws.mb, u, ws.kinematics, qd);
      auto c = Clock::now();
      ws.gravity.clear();
      ws.limits.clear();
      mb.gravityForces(ws.kinematics, ws.gravity);
      mb.limitForces(q, u, ws.limits);
      auto d = Clock::now();
      mb.accelerations(*ws.mb, ws.gravity, ydot.data() + e.qSlice().size);
      auto f = Clock::now();
      t_pos += seconds(a, b);
      t_vel += seconds(b, c);
      t_force += seconds(c, d);
      t_acc += seconds(d, f);
    }
    const double k = 1e6 / reps;
    std::printf("  stage 1 positions (realize Position, poses):      %.2f us\n", k * t_pos);
    std::printf("  stage 3 velocities (realize Velocity, q-dot):     %.2f us\n", k * t_vel);
    std::printf("  stage 7 intrinsic forces (gravity, limits):       %.2f us\n", k * t_force);
    std::printf("  stage 8 accelerations (realize Dynamics, ABA):    %.2f us\n", k * t_acc);
  }

  // Per block: each stage's cost in one evaluation (the state after the warm-up).
  if (e.numBlocks() > 0) {
    e.evaluate(0.0, y.data(), hist, warm.discrete().data(), ws, ydot.data());  // fills the workspace
    std::printf("  per block (sense = kinematics-derived quantities; signals = outputs and neuron inputs):\n");
    for (std::size_t b = 0; b < e.numBlocks(); ++b) {
      const auto& blk = e.block(b);
      const auto sl = e.blockSlice(b);
      dynamics::EvalContext ctx = e.context(b, 0.0, warm.discrete().data(), ws);
      std::vector<double> vals(blk.signalNames().size()), slopes(vals.size());
      dynamics::ForceBuffer fb("bench", e.hasMultibody() ? e.uSlice().size : 0,
                               e.hasMultibody() ? e.multibody().segments() : 0);
      double ts = 0, tsig = 0, td = 0, tf = 0;
      const int n = std::max(reps / 4, 100);
      for (int i = 0; i < n; ++i) {
        auto a = Clock::now();
        blk.sense(ctx, y.data() + sl.offset);
        auto b2 = Clock::now();
        blk.signals(ctx, y.data() + sl.offset, nullptr, vals.data(), nullptr);
        auto c = Clock::now();
        blk.derivatives(ctx, y.data() + sl.offset, ydot.data() + sl.offset);
        auto d = Clock::now();
        if (blk.appliesForces()) blk.forces(ctx, y.data() + sl.offset, fb);
        auto f = Clock::now();
        ts += seconds(a, b2);
        tsig += seconds(b2, c);
        td += seconds(c, d);
        tf += seconds(d, f);
      }
      const double k = 1e6 / n;
      std::printf("  %-10s %4zu states: sense %.2f us, signals %.2f us, derivatives %.2f us, forces %.2f us\n",
                  blk.name().c_str(), sl.size, k * ts, k * tsig, k * td, k * tf);
    }
    // Learning: one discrete update (all blocks that learn).
    std::vector<bool> all(e.numBlocks(), true);
    std::vector<double> d = warm.discrete();
    bool learns = false;
    for (std::size_t b = 0; b < e.numBlocks(); ++b) learns = learns || e.updateIntervals()[b] > 0;
    if (learns) {
      const int n = 200;
      auto a = Clock::now();
      for (int i = 0; i < n; ++i) e.update(0.0, y.data(), hist, d.data(), ws, all);
      const double us = 1e6 * seconds(a, Clock::now()) / n;
      double per_s = 0;
      for (double iv : e.updateIntervals())
        if (iv > 0) per_s += 1.0 / iv;
      std::printf("  learning: %.2f us per update (including one RHS-like preparation), %.0f updates per simulated s\n",
                  us, per_s);
    }
  }

  // Per accepted step, outside the RHS: the delay recording (the signals at the accepted
  // state), the between-step states' advance (one step of 1 ms, at the bench's state), and
  // what the sampling costs per sample at each level.
  std::printf("  per accepted step, outside the RHS:\n");
  {
    e.evaluate(0.0, y.data(), hist, warm.discrete().data(), ws, ydot.data());
    std::vector<double> d = warm.discrete();
    std::vector<double> vals(e.numDelayedSignals()), slopes(vals.size());
    const int n = std::max(reps, 100);
    auto a = Clock::now();
    for (int i = 0; i < n; ++i) e.delayedSignals(0.0, y.data(), ydot.data(), hist, d.data(), ws, vals.data(), slopes.data());
    std::printf("    delay recording (Engine::delayedSignals, %zu columns): %.2f us\n", e.numDelayedSignals(),
                1e6 * seconds(a, Clock::now()) / n);
    for (std::size_t b = 0; b < e.numBlocks(); ++b) {
      if (e.stepStateSlice(b).size == 0) continue;
      std::vector<double> z(d.begin() + static_cast<long>(e.stepStateSlice(b).offset),
                            d.begin() + static_cast<long>(e.stepStateSlice(b).offset + e.stepStateSlice(b).size));
      MovingStateSense sense(e, b, y.data(), ydot.data(), z[1], d.data(), ws);
      const int m = std::max(reps / 4, 20);
      double tz = z[1];
      a = Clock::now();
      for (int i = 0; i < m; ++i) {
        tz += 1e-3;
        e.block(b).advanceStepState(sense, tz, z.data());
      }
      std::printf("    %s: between-step advance over a 1 ms step (along a uniform motion): %.2f us, %.2f senses\n",
                  e.block(b).name().c_str(), 1e6 * seconds(a, Clock::now()) / m, static_cast<double>(sense.senses) / m);
    }
    using Needs = dynamics::Engine::SampleNeeds;
    const char* names[] = {"nothing", "kinematics", "sense (stages 1-6)", "full evaluation"};
    for (Needs lv : {Needs::Kinematics, Needs::Sense, Needs::Evaluation}) {
      double rate = 0;  // the level's samples per simulated second (the densest group of that level)
      for (std::size_t g = 0; g < e.outputGroups().size(); ++g)
        if (e.sampleNeeds(g) == lv) rate = std::max(rate, cm.settings.sampling[g].rate);
      if (rate <= 0) continue;
      const int m = std::max(reps / 4, 20);
      a = Clock::now();
      for (int i = 0; i < m; ++i) e.prepareSample(lv, 0.0, y.data(), hist, d.data(), ws);
      const double us = 1e6 * seconds(a, Clock::now()) / m;
      std::printf("    sampling, %s: %.2f us per sample, densest group %.0f Hz: %.2f ms per simulated s\n",
                  names[static_cast<int>(lv)], us, rate, 1e-3 * us * rate);
    }
  }

  // A whole run: cost per accepted step and per simulated second.
  dynamics::Simulation sim(e, cm.settings, cm.seed);
  dynamics::MemorySink sink2(e.outputGroups());
  sim.start();
  const double w0 = wallNow();
  t0 = Clock::now();
  sim.run(sink2, "");
  const double wall = seconds(t0, Clock::now());
  const double wall_clock = wallNow() - w0;
  const auto s = sim.stats();
  std::printf("run of %.3g simulated s: %.3f s CPU (%.3f s wall), %.4g simulated s per CPU s\n", sim.t(), wall, wall_clock,
              sim.t() / wall);
  std::printf("  %ld steps (%.1f per simulated s), %ld RHS evaluations (%.1f per simulated s, %.2f per step)\n",
              s.steps, s.steps / sim.t(), s.rhs_evals, s.rhs_evals / sim.t(),
              static_cast<double>(s.rhs_evals) / s.steps);
  std::printf("  error test failures %ld, Newton/fixed-point iterations %ld, convergence failures %ld, linear "
              "iterations %ld, Jacobian evaluations %ld, restarts %ld\n",
              s.error_test_fails, s.nonlin_iters, s.nonlin_conv_fails, s.lin_iters, s.jac_evals, s.reinits);
  std::printf("  one accepted step: %.2f us CPU (RHS evaluations, delay recording, sampling, CVODE), of which RHS %.2f us\n",
              1e6 * wall / s.steps, rhs_us * static_cast<double>(s.rhs_evals) / s.steps);
  // Memory: the delay history at the end (samples held, capacity, bytes) and a checkpoint's
  // size and cost (payload, then the file written, synced and renamed).
  const dynamics::DelayBank& bank = sim.history();
  const double bank_mb = 1e-6 * static_cast<double>(bank.capacity()) * (1 + 2 * bank.signals()) * sizeof(double);
  std::printf("delay history: %zu columns, %zu samples held over the last %.3g s (capacity %zu): %.1f MB\n",
              bank.signals(), bank.samples(), bank.samples() > 1 ? bank.lastTime() - bank.firstTime() : 0.0,
              bank.capacity(), bank_mb);
  {
    const auto dir = std::filesystem::temp_directory_path() / ("bench_engine_ck_" + std::to_string(::getpid()));
    const double a = wallNow();
    const auto path = dynamics::writeCheckpoint(dir, 1, [&](std::ostream& os) { sim.writeCheckpointPayload(os, sink2); });
    const double b = wallNow();
    std::printf("checkpoint: %.1f MB, %.3f s to stream into its file and sync it (wall)\n",
                1e-6 * static_cast<double>(std::filesystem::file_size(path)), b - a);
    std::error_code ec;
    std::filesystem::remove_all(dir, ec);
  }
  rusage ru{};
  getrusage(RUSAGE_SELF, &ru);
  std::printf("peak resident set: %.0f MB (the process: both runs and their in-memory samples)\n",
              static_cast<double>(ru.ru_maxrss) / 1024.0);
  return 0;
} catch (const std::exception& ex) {
  std::fprintf(stderr, "bench_engine: %s\n", ex.what());
  return 2;
}
