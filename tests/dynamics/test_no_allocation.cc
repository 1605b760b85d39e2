// The blocks' stages of the right-hand side allocate nothing (DESIGN.md: scratch is sized at
// build time): every global operator new of this executable counts while counting is on, and
// the sense, signals, derivatives and forces of every block of the one-joint model (muscles,
// circuit, skin with its typed workspace) must count zero. (A whole evaluation is not checked:
// Simbody's calcAccelerationIgnoringConstraints, stage 8, allocates its temporaries.)

#include <doctest/doctest.h>

#include <algorithm>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <random>
#include <new>
#include <string>
#include <vector>

#include "dynamics/memory_sink.h"
#include "dynamics/simulation.h"
#include "dynamics/skin_block.h"
#include "scenarios/models.h"

namespace {
bool g_counting = false;
long g_allocations = 0;
void* counted(std::size_t n) {
  if (g_counting) ++g_allocations;
  if (void* p = std::malloc(n ? n : 1)) return p;
  throw std::bad_alloc();
}
}  // namespace

void* operator new(std::size_t n) { return counted(n); }
void* operator new[](std::size_t n) { return counted(n); }
void operator delete(void* p) noexcept { std::free(p); }
void operator delete[](void* p) noexcept { std::free(p); }
void operator delete(void* p, std::size_t) noexcept { std::free(p); }
void operator delete[](void* p, std::size_t) noexcept { std::free(p); }

TEST_CASE("the blocks' RHS stages allocate nothing") {
  using namespace fetalsim;
  for (const char* layout : {"uniform", "uneven"}) {
    INFO(layout);
    auto sc = scenarios::Scenario::fromString(
        "[model]\nfile = \"" + std::string(FETALSIM_MODEL_DIR) + "/simple/" + layout + ".toml\"\n", "test");
    sc.set("run.duration=0.2");
    auto cm = scenarios::compile(sc);
    dynamics::Simulation sim(*cm.engine, cm.settings, 1);
    dynamics::MemorySink sink(cm.engine->outputGroups());
    sim.start();
    sim.run(sink, "");  // delay lines filled, learning under way
    const dynamics::Engine& e = *cm.engine;
    dynamics::Workspace ws = e.makeWorkspace();
    dynamics::DelayBank bank = e.makeDelayBank(0.001);
    std::vector<double> zeros(e.numDelayedSignals(), 0.0);
    bank.reset(0.0, zeros.data(), zeros.data());
    std::vector<double> y = sim.y(), d = sim.discrete(), ydot(y.size());
    e.evaluate(0.5, y.data(), bank, d.data(), ws, ydot.data());  // warm
    dynamics::ForceBuffer fb("test", e.uSlice().size, e.multibody().segments());
    for (std::size_t b = 0; b < e.numBlocks(); ++b) {
      INFO(e.block(b).name());
      const dynamics::OdeBlock& blk = e.block(b);
      const dynamics::Slice sl = e.blockSlice(b);
      const dynamics::EvalContext ctx = e.context(b, 0.5, d.data(), ws);
      std::vector<double> values(blk.signalNames().size()), slopes(values.size());
      g_allocations = 0;
      g_counting = true;
      blk.sense(ctx, y.data() + sl.offset);
      blk.signals(ctx, y.data() + sl.offset, ydot.data() + sl.offset, values.data(), slopes.data());
      blk.derivatives(ctx, y.data() + sl.offset, ydot.data() + sl.offset);
      if (blk.appliesForces()) blk.forces(ctx, y.data() + sl.offset, fb);
      g_counting = false;
      CHECK(g_allocations == 0);
    }
    CHECK(e.numBlocks() == 3);
  }
}

TEST_CASE("the skin's sense with self-contact allocates nothing (two overlapping balls)") {
  using namespace fetalsim;
  std::string model = "[model]\nname = \"balls\"\n[self_contact]\n";
  for (const char* seg : {"a", "b"})
    model += std::string("[[segment]]\nname = \"") + seg + "\"\njoint = \"free\"\nsolid = { shape = \"skin\", density = 1000.0 }\n" +
             "initial = { translation = [" + (seg[0] == 'a' ? "-0.018" : "0.018") + ", 0.0, 0.0], speeds = [0.0, 0.0, 1.0, 0.1, 0.0, 0.0] }\n" +
             "[[skin]]\nsegment = \"" + seg + "\"\nshape = \"ellipsoid\"\nsemi_axes = [0.02, 0.02, 0.02]\n";
  const std::string file = (std::filesystem::temp_directory_path() / "fetalsim_no_alloc_balls.toml").string();
  std::ofstream(file) << model;
  auto cm = scenarios::compile(scenarios::Scenario::fromString("[model]\nfile = \"" + file + "\"\n", "test"));
  std::filesystem::remove(file);
  const dynamics::Engine& e = *cm.engine;
  dynamics::Workspace ws = e.makeWorkspace();
  dynamics::DelayBank bank = e.makeDelayBank(0.001);
  std::mt19937_64 rng(1);
  std::vector<double> y(e.stateSize()), ydot(y.size());
  e.initialState(rng, y.data());
  e.evaluate(0.0, y.data(), bank, nullptr, ws, ydot.data());  // warm
  REQUIRE(e.numBlocks() == 1);
  const dynamics::EvalContext ctx = e.context(0, 0.0, nullptr, ws);
  dynamics::ForceBuffer fb("test", e.uSlice().size, e.multibody().segments());
  g_allocations = 0;
  g_counting = true;
  e.block(0).sense(ctx, y.data() + e.blockSlice(0).offset);
  e.block(0).forces(ctx, y.data() + e.blockSlice(0).offset, fb);
  g_counting = false;
  CHECK(g_allocations == 0);
  CHECK(fb.body[3] < 0);  // they touch: a is pushed to -x
}

TEST_CASE("the skin's sensors advanced between steps allocate nothing") {
  // The block's own work between steps: the halving, the holds (fixed-size Eigen) and the
  // sampling; its senses here return one evaluation's context (Simbody's realize, which the
  // engine's sensing calls, allocates its own temporaries, as in the delay recording).
  using namespace fetalsim;
  auto sc = scenarios::Scenario::fromString(
      "[model]\nfile = \"" + std::string(FETALSIM_MODEL_DIR) + "/simple/uneven.toml\"\n", "test");
  sc.set("run.duration=0.2");
  sc.set("skin.sensors=between_steps");
  sc.set("skin.sensor_tol=1e-9");  // every step halved to the end
  auto cm = scenarios::compile(sc);
  dynamics::Simulation sim(*cm.engine, cm.settings, 1);
  dynamics::MemorySink sink(cm.engine->outputGroups());
  sim.start();
  sim.run(sink, "");
  const dynamics::Engine& e = *cm.engine;
  REQUIRE(e.hasStepStates());
  const std::size_t b = e.numBlocks() - 1;
  REQUIRE(e.block(b).name() == "skin");
  dynamics::Workspace ws = e.makeWorkspace();
  std::vector<double> y = sim.y(), d = sim.discrete(), ydot(y.size(), 0.0);
  e.evaluate(sim.t(), y.data(), sim.history(), d.data(), ws, ydot.data());
  struct Sensed : dynamics::StepSense {
    dynamics::EvalContext ctx;
    const dynamics::EvalContext& at(double) override { return ctx; }
  } sense;
  sense.ctx = e.context(b, sim.t(), d.data(), ws);
  double* z = d.data() + e.stepStateSlice(b).offset;
  std::vector<double> row(e.outputGroups()[e.findGroup("skin")].width());
  // Drives that differ from the last step's, so that the halving runs.
  auto& sk = dynamic_cast<dynamics::SkinWorkspace&>(*sense.ctx.workspace);
  for (double& p : sk.p_point) p += 50.0;
  g_allocations = 0;
  g_counting = true;
  e.block(b).advanceStepState(sense, sim.t() + 1e-3, z);
  e.block(b).sampleStepState(sense, sim.t() + 0.5e-3, z, row.data());
  g_counting = false;
  CHECK(g_allocations == 0);
}

namespace {
// A sink that keeps nothing (and so allocates nothing).
struct NullSink final : fetalsim::dynamics::OutputSink {
  long rows_appended = 0;
  void append(std::size_t, double, const double*) override { ++rows_appended; }
  void flush(double, const fetalsim::dynamics::SolverStats&) override {}
  std::vector<std::uint64_t> rows() const override { return {}; }
  void truncate(const std::vector<std::uint64_t>&) override {}
};
}  // namespace

TEST_CASE("the step loop of a one-joint run allocates only in Simbody's stage 8") {
  // Simulation::run over the accepted steps after a warm-up (delay lines full, learning under
  // way, every buffer at its size), with a sink that keeps nothing: every allocation counted.
  // What allocates there is known (found by backtraces of every allocation): Simbody's
  // calcAccelerationIgnoringConstraints, stage 8, in every full evaluation (the RHS
  // evaluations and the sites' samples) and once more at each stop (the learning's, every
  // 10 ms); and containers that grow by doubling
  // when the steps get shorter than before (the delay lines, the list of due samples: a few
  // times in a run). The count must stay within that bound: one allocation more per step (in
  // the delay recording, the sampling, the skin or CVODE's step) exceeds it.
  // Twice: with the model's default solver (Adams, fixed point) and with Newton's structured
  // solve (its Jacobian's RHS evaluations count among the evaluations).
  using namespace fetalsim;
  for (const char* solver : {"solver.iteration=auto", "solver.linear_solver=structured"}) {
  CAPTURE(solver);
  auto sc = scenarios::Scenario::fromString(
      "[model]\nfile = \"" + std::string(FETALSIM_MODEL_DIR) + "/simple/uneven.toml\"\n", "test");
  sc.set("run.duration=0.5");
  sc.set(solver);
  if (std::string(solver) != "solver.iteration=auto") sc.set("solver.iteration=newton");
  auto cm = scenarios::compile(sc);
  const dynamics::Engine& e = *cm.engine;
  // Stage 8's allocations per full evaluation, at a state of the run.
  long per_evaluation = 0;
  {
    dynamics::Simulation warm(e, cm.settings, 1);
    NullSink sink;
    warm.start();
    dynamics::Workspace ws = e.makeWorkspace();
    std::vector<double> y = warm.y(), d = warm.discrete(), ydot(y.size());
    e.evaluate(0.0, y.data(), warm.history(), d.data(), ws, ydot.data());
    g_allocations = 0;
    g_counting = true;
    e.evaluate(0.0, y.data(), warm.history(), d.data(), ws, ydot.data());
    g_counting = false;
    per_evaluation = g_allocations;
  }
  MESSAGE("allocations per full evaluation (Simbody's stage 8): " << per_evaluation);
  dynamics::Simulation sim(e, cm.settings, 1);
  NullSink sink;
  sim.start();
  const double t_count = 0.3;  // counting from here to the end
  long steps = 0, rhs0 = 0;
  sim.run(sink, "", [&](double t, double) {
    if (t >= t_count) {
      if (!g_counting) {
        rhs0 = sim.stats().rhs_evals;
        g_allocations = 0;
        g_counting = true;
      } else {
        ++steps;
      }
    }
  });
  g_counting = false;
  const long allocations = g_allocations;
  const long rhs = sim.stats().rhs_evals - rhs0;
  // Full evaluations beside CVODE's: the sites' samples (one per sample time of "sites").
  const double sites_rate = cm.settings.sampling[e.findGroup("sites")].rate;
  const long site_samples = std::lround((sim.t() - t_count) * sites_rate) + 1;
  const long updates = std::lround((sim.t() - t_count) / 0.01) + 1;  // = stops
  const long growth = 32;
  MESSAGE(steps << " steps, " << rhs << " RHS evaluations, " << site_samples << " site samples, " << updates
                << " learning updates: " << allocations << " allocations ("
                << static_cast<double>(allocations) / static_cast<double>(steps) << " per step)");
  REQUIRE(steps > 100);
  CHECK(allocations <= per_evaluation * (rhs + site_samples + updates) + growth);
  }
}
