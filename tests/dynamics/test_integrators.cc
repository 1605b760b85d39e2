// The integrators behind integrator.h: semi-implicit Euler is first order and keeps an
// undamped pendulum's energy bounded (explicit Euler's grows); Simbody's RK-Merson error falls
// with its accuracy and it matches CVODE; CPodes BDF and Adams agree with CVODE; every new
// method runs a model with delays against its analytic solution; a bad solver.fixed_step is an
// error naming it; a run resumed from a checkpoint equals the uninterrupted one bit for bit.
#include <doctest/doctest.h>

#include <cmath>
#include <cstring>
#include <functional>
#include <memory>
#include <random>
#include <stdexcept>
#include <string>

#include "dynamics/cvode_driver.h"
#include "dynamics/engine.h"
#include "resume_support.h"
#include "dynamics/integrator.h"
#include "dynamics/memory_sink.h"
#include "dynamics/multibody.h"
#include "dynamics/simulation.h"
#include "scenarios/models.h"

using namespace fetalsim;
using namespace fetalsim::dynamics;

namespace {
constexpr double kMass = 1.0, kLc = 0.25, kIzz = 0.02, kG = 9.81;

// One pin link swinging in gravity, no springs, limits or damping.
BodyDescription pendulum(double angle) {
  BodyDescription b;
  b.gravity = {0, -kG, 0};
  Segment s;
  s.name = "link";
  s.parent = -1;
  s.mass = kMass;
  s.com = {0, -kLc, 0};
  s.inertia = Eigen::Vector3d(0.02, 0.002, kIzz).asDiagonal();
  s.joint = JointType::Pin;
  s.initial_angles[0] = angle;
  b.segments.push_back(s);
  return b;
}

// E = ½·I_O·θ̇² − m·g·l_c·cos θ.
double energy(const double* y) {
  const double Io = kIzz + kMass * kLc * kLc;
  return 0.5 * Io * y[1] * y[1] - kMass * kG * kLc * std::cos(y[0]);
}

std::unique_ptr<Engine> finalized(const BodyDescription& b) {
  auto e = std::make_unique<Engine>(std::make_unique<Multibody>(b));
  e->finalize();
  return e;
}

struct Bench {
  std::unique_ptr<Engine> owner;
  Engine& engine;
  Workspace ws;
  DelayBank none;
  std::vector<double> y0;
  explicit Bench(const BodyDescription& b)
      : owner(finalized(b)), engine(*owner), ws(engine.makeWorkspace()), none(engine.makeDelayBank(0.01)) {
    std::mt19937_64 rng(1);
    y0.resize(engine.stateSize());
    engine.initialState(rng, y0.data());
  }
  RhsFunction rhs() {
    return [this](double t, const double* y, double* yd) {
      engine.evaluate(t, y, none, nullptr, ws, yd);
      return 0;
    };
  }
  IntegratorModel model() const {
    IntegratorModel m;
    m.n = engine.stateSize();
    m.body = &engine.multibody();
    m.q_offset = engine.qSlice().offset;
    m.nq = engine.qSlice().size;
    m.u_offset = engine.uSlice().offset;
    m.nu = engine.uSlice().size;
    return m;
  }
  // Integrate to t_end with the given options; returns the final state and the integrator's
  // step count through *steps.
  std::vector<double> run(const SolverOptions& o, double t_end, long* steps = nullptr,
                          const std::function<void(const Integrator&)>& each = {}) {
    auto integ = makeIntegrator(model(), o, rhs());
    integ->reinit(0.0, y0.data());
    while (integ->t() < t_end) {
      integ->step(t_end);
      if (each) each(*integ);
    }
    CHECK(integ->reachedStop());
    CHECK(integ->t() == t_end);
    if (steps) *steps = integ->stats().steps;
    return std::vector<double>(integ->y(), integ->y() + integ->size());
  }
};

SolverOptions opts(Method m, double rtol, double atol) {
  SolverOptions o;
  o.method = m;
  o.rtol = rtol;
  o.atol = atol;
  return o;
}

double maxDiff(const std::vector<double>& a, const std::vector<double>& b) {
  double d = 0;
  for (std::size_t i = 0; i < a.size(); ++i) d = std::max(d, std::abs(a[i] - b[i]));
  return d;
}

scenarios::CompiledModel model(const std::string& kind, const std::vector<std::string>& sets) {
  const std::string dir = FETALSIM_MODEL_DIR;
  const std::string text = kind == "chain"            ? "[model]\nfile = \"" + dir + "/validation/chain.toml\"\n"
                         : kind == "delayed_feedback" ? "[model]\nkind = \"delayed_feedback\"\nfile = \"" + dir + "/validation/oscillator.toml\"\n"
                         : kind == "simple"           ? "[model]\nfile = \"" + dir + "/simple/uneven.toml\"\n"
                                                      : "[model]\nkind = \"" + kind + "\"\n";
  auto sc = scenarios::Scenario::fromString(text, "test");
  for (const auto& s : sets) sc.set(s);
  return scenarios::compile(sc);
}

bool sameBits(const std::vector<double>& a, const std::vector<double>& b) {
  return a.size() == b.size() && (a.empty() || std::memcmp(a.data(), b.data(), a.size() * sizeof(double)) == 0);
}

// y' = -y(t - 1), y = 1 for t <= 0, on [2, 3].
double delayEquationExact3(double t) { return 1 - t + 0.5 * (t - 1) * (t - 1) - (t - 2) * (t - 2) * (t - 2) / 6; }

const char* const kNewMethods[] = {"rk_merson", "cpodes_bdf", "cpodes_adams", "semi_implicit_euler"};
}  // namespace

TEST_CASE("semi-implicit Euler is first order on a pendulum") {
  Bench b(pendulum(1.0));
  const double T = 1.0;
  const auto ref = b.run(opts(Method::Bdf, 1e-12, 1e-14), T);
  SolverOptions o = opts(Method::SemiImplicitEuler, 1e-6, 1e-8);
  double err[2];
  long steps[2];
  for (int i = 0; i < 2; ++i) {
    o.fixed_step = i == 0 ? 1e-3 : 5e-4;
    err[i] = maxDiff(b.run(o, T, &steps[i]), ref);
  }
  CHECK(steps[0] == 1000);
  CHECK(steps[1] == 2000);
  MESSAGE("errors " << err[0] << " " << err[1]);
  CHECK(err[0] > 1e-6);  // a real, measurable error
  CHECK(err[0] / err[1] >= 1.7);
  CHECK(err[0] / err[1] <= 2.3);
}

TEST_CASE("semi-implicit Euler keeps an undamped pendulum's energy bounded, explicit Euler's grows") {
  Bench b(pendulum(1.0));
  const double h = 2e-3, T = 20.0;  // about 19 periods (period ≈ 1.07 s)
  const double E0 = energy(b.y0.data());
  SolverOptions o = opts(Method::SemiImplicitEuler, 1e-6, 1e-8);
  o.fixed_step = h;
  double dev_first = 0, dev_last = 0;  // largest |E - E0| over the first and the last 5 s
  b.run(o, T, nullptr, [&](const Integrator& in) {
    const double d = std::abs(energy(in.y()) - E0);
    if (in.t() <= 5.0) dev_first = std::max(dev_first, d);
    if (in.t() >= T - 5.0) dev_last = std::max(dev_last, d);
  });
  // Explicit Euler by hand on the same RHS and step.
  std::vector<double> y = b.y0, yd(y.size());
  auto f = b.rhs();
  for (long k = 0; k < static_cast<long>(T / h + 0.5); ++k) {
    f(k * h, y.data(), yd.data());
    for (std::size_t i = 0; i < y.size(); ++i) y[i] += h * yd[i];
  }
  const double explicit_growth = energy(y.data()) - E0;
  MESSAGE("semi-implicit |dE| first 5 s " << dev_first << ", last 5 s " << dev_last << "; explicit dE " << explicit_growth);
  const double scale = kMass * kG * kLc;  // the energy's scale (J)
  CHECK(dev_first > 0);
  CHECK(dev_last < 0.02 * scale);     // bounded: O(h) oscillation, no secular drift:
  CHECK(dev_last < 1.5 * dev_first);  // the last 5 s deviate no more than the first 5 s
  CHECK(explicit_growth > 0.1 * scale);          // explicit Euler gains energy
  CHECK(explicit_growth > 10 * dev_last);
}

TEST_CASE("RK Merson's error falls with its accuracy and it matches CVODE") {
  Bench b(pendulum(1.0));
  const double T = 2.0;
  const auto ref = b.run(opts(Method::Bdf, 1e-12, 1e-14), T);
  long s4 = 0, s7 = 0;
  const double e4 = maxDiff(b.run(opts(Method::RkMerson, 1e-4, 1e-6), T, &s4), ref);
  const double e7 = maxDiff(b.run(opts(Method::RkMerson, 1e-7, 1e-9), T, &s7), ref);
  MESSAGE("errors " << e4 << " at 1e-4 (" << s4 << " steps), " << e7 << " at 1e-7 (" << s7 << " steps)");
  CHECK(e4 >= 10 * e7);
  CHECK(s7 > s4);
  // Within the tolerance: the global error at accuracy 1e-7 over two periods stays below
  // 100 × the accuracy times the state's scale (|θ̇| up to about 5 rad/s).
  CHECK(e7 < 1e-7 * 100 * 5);
  const auto cv = b.run(opts(Method::Adams, 1e-7, 1e-9), T);
  CHECK(maxDiff(b.run(opts(Method::RkMerson, 1e-7, 1e-9), T), cv) < 1e-4);
}

TEST_CASE("RK Merson weighs each state's error by its absolute tolerance") {
  // Two identical decaying states, one with a loose atol: the step count falls when the
  // atol of every state is loosened (the z weights are rtol/atol), and per-state atols are
  // used (only loosening both changes as much as loosening the shared atol).
  const RhsFunction f = [](double, const double* y, double* yd) {
    yd[0] = -y[0] + std::sin(10 * y[1]);
    yd[1] = 1;
    return 0;
  };
  auto steps = [&](const SolverOptions& o) {
    IntegratorModel m;
    m.n = 2;
    auto in = makeIntegrator(m, o, f);
    const double y0[2] = {1e-3, 0};
    in->reinit(0, y0);
    while (in->t() < 5) in->step(5);
    return in->stats().steps;
  };
  SolverOptions tight = opts(Method::RkMerson, 1e-6, 1e-12), loose = opts(Method::RkMerson, 1e-6, 1e-3);
  SolverOptions per = tight;
  per.atol_per_state = {1e-3, 1e-3};
  const long st = steps(tight), sl = steps(loose), sp = steps(per);
  MESSAGE("RK Merson steps: tight atol " << st << ", loose " << sl << ", per state " << sp);
  CHECK(sl < st);
  CHECK(sp == sl);
}

TEST_CASE("CPodes BDF and Adams agree with CVODE") {
  BodyDescription two = pendulum(1.0);
  Segment s2 = two.segments[0];
  s2.name = "link1";
  s2.parent = 0;
  s2.X_PF.translation() = Eigen::Vector3d(0, -0.5, 0);
  s2.initial_angles[0] = -0.5;
  two.segments.push_back(s2);
  Bench b(two);
  const double T = 1.0;
  const auto ref = b.run(opts(Method::Bdf, 1e-12, 1e-14), T);
  for (Method m : {Method::CpodesBdf, Method::CpodesAdams}) {
    long steps = 0;
    const auto y = b.run(opts(m, 1e-8, 1e-10), T, &steps);
    MESSAGE("method " << static_cast<int>(m) << ": " << steps << " steps, max diff " << maxDiff(y, ref));
    CHECK(steps > 10);
    CHECK(maxDiff(y, ref) < 1e-5);
  }
}

TEST_CASE("the new methods solve the delay equation and the delayed feedback model") {
  for (const char* m : kNewMethods) {
    INFO(std::string(m));
    const bool euler = std::string(m) == "semi_implicit_euler";
    auto cm = model("delay_equation", {"run.duration=3", "solver.rtol=1e-9", "solver.atol=1e-11", "solver.max_step=0.01",
                                       "output.checkpoint_interval=0", std::string("solver.method=") + m});
    Simulation sim(*cm.engine, cm.settings, cm.seed);
    MemorySink sink(cm.engine->outputGroups());
    sim.start();
    sim.run(sink, "");
    const double err = std::abs(sim.y()[0] - delayEquationExact3(3.0));
    MESSAGE(std::string(m) << ": z(3) error " << err << ", steps " << sim.stats().steps << ", rhs " << sim.stats().rhs_evals);
    CHECK(sim.t() == 3.0);
    CHECK(err < (euler ? 1e-4 : 1e-6));  // Euler at 1e-4 s: O(h)
    CHECK(sim.stats().steps > 0);
    CHECK(sim.stats().rhs_evals >= sim.stats().steps);
  }
  // A body through a delay line: each method against CVODE at a tight tolerance.
  auto ref_cm = model("delayed_feedback", {"run.duration=1", "solver.rtol=1e-11", "solver.atol=1e-13"});
  Simulation ref(*ref_cm.engine, ref_cm.settings, ref_cm.seed);
  MemorySink ref_sink(ref_cm.engine->outputGroups());
  ref.start();
  ref.run(ref_sink, "");
  for (const char* m : kNewMethods) {
    INFO(std::string(m));
    const bool euler = std::string(m) == "semi_implicit_euler";
    auto cm = model("delayed_feedback", {"run.duration=1", "solver.rtol=1e-9", "solver.atol=1e-11",
                                         std::string("solver.method=") + m});
    Simulation sim(*cm.engine, cm.settings, cm.seed);
    MemorySink sink(cm.engine->outputGroups());
    sim.start();
    sim.run(sink, "");
    double scale = 0;
    for (double v : ref.y()) scale = std::max(scale, std::abs(v));
    MESSAGE(std::string(m) << ": delayed_feedback max diff " << maxDiff(sim.y(), ref.y()) << " (state scale " << scale << ")");
    CHECK(maxDiff(sim.y(), ref.y()) < (euler ? 1e-2 : 1e-5) * std::max(scale, 1.0));
  }
}

TEST_CASE("every new method runs on through discrete updates that keep the integrator going") {
  // The one-joint model's learning updates every 0.01 s stop the loop without a restart
  // (learning.reinit false): the integrator continues from a stop it returned at.
  for (const char* m : kNewMethods) {
    INFO(std::string(m));
    auto cm = model("simple", {"run.duration=0.05", "solver.rtol=1e-6", "solver.atol=1e-8",
                               "output.checkpoint_interval=0", std::string("solver.method=") + m});
    Simulation sim(*cm.engine, cm.settings, cm.seed);
    MemorySink sink(cm.engine->outputGroups());
    sim.start();
    sim.run(sink, "");
    CHECK(sim.t() == 0.05);
    CHECK(sim.stats().reinits < 5);  // the updates at 0.01, 0.02, ... did not restart it
  }
}

TEST_CASE("a bad solver.fixed_step is an error naming the key") {
  auto message = [](const std::vector<std::string>& sets) -> std::string {
    try {
      model("delayed_feedback", sets);
    } catch (const std::exception& e) {
      return e.what();
    }
    return "";
  };
  // At or above the smallest delay (0.05 s).
  const std::string big = message({"solver.method=semi_implicit_euler", "solver.fixed_step=0.05"});
  CHECK(big.find("solver.fixed_step") != std::string::npos);
  CHECK(big.find("0.05") != std::string::npos);
  for (const char* v : {"solver.fixed_step=0", "solver.fixed_step=-1e-3"}) {
    const std::string e = message({"solver.method=semi_implicit_euler", v});
    INFO(v << ": " << e);
    CHECK(e.find("solver.fixed_step") != std::string::npos);
  }
  // A good one is accepted; another method ignores the key.
  CHECK(message({"solver.method=semi_implicit_euler", "solver.fixed_step=1e-3"}).empty());
  CHECK(message({"solver.method=adams", "solver.fixed_step=0.05"}).empty());
  // The factory itself, for callers without a scenario.
  Bench b(pendulum(0.5));
  SolverOptions o = opts(Method::SemiImplicitEuler, 1e-6, 1e-8);
  o.fixed_step = 0;
  try {
    makeIntegrator(b.model(), o, b.rhs());
    FAIL("a zero fixed step was accepted");
  } catch (const std::invalid_argument& e) {
    CHECK(std::string(e.what()).find("solver.fixed_step") != std::string::npos);
  }
}

TEST_CASE("each new method: a run resumed from a checkpoint equals the uninterrupted run bit for bit") {
  for (const char* m : kNewMethods) {
    for (const std::string kind : {"chain", "delayed_feedback", "delay_equation"}) {
      INFO(std::string(m) << " on " << kind);
      const std::string method = std::string("solver.method=") + m;
      auto cm = model(kind, {"run.duration=1", "output.checkpoint_interval=0.5", method});
      auto cm1 = model(kind, {"run.duration=0.5", "output.checkpoint_interval=0.5", method});
      const auto run = testing::runAndResume(cm, cm1);
      const MemorySink& sink_full = *run.sink_full;
      const MemorySink& sink_part = *run.sink_part;
      CHECK(run.t_restored == 0.5);
      CHECK(sameBits(run.full->y(), run.resumed->y()));
      CHECK(run.full->stats().steps == run.resumed->stats().steps);
      CHECK(run.full->stats().rhs_evals == run.resumed->stats().rhs_evals);
      for (std::size_t g = 0; g < cm.engine->outputGroups().size(); ++g) {
        CHECK(sameBits(sink_full.times(g), sink_part.times(g)));
        std::vector<double> a, b;
        for (std::size_t r = 0; r < sink_full.times(g).size(); ++r)
          for (std::size_t c = 0; c < cm.engine->outputGroups()[g].width(); ++c) {
            a.push_back(sink_full.at(g, r, c));
            if (r < sink_part.times(g).size()) b.push_back(sink_part.at(g, r, c));
          }
        CHECK(sameBits(a, b));
      }
    }
  }
}

TEST_CASE("a failing right-hand side: its exception comes through, a persistent NaN is a SolverError") {
  IntegratorModel m;
  m.n = 1;
  for (Method meth : {Method::RkMerson, Method::CpodesBdf, Method::CpodesAdams, Method::SemiImplicitEuler}) {
    INFO(static_cast<int>(meth));
    SolverOptions o = opts(meth, 1e-6, 1e-8);
    o.fixed_step = 1e-3;
    const double y0[1] = {1.0};
    // An exception thrown by f at t > 0.5 reaches the caller as itself.
    auto thrower = makeIntegrator(m, o, [](double t, const double* y, double* yd) {
      if (t > 0.5) throw std::domain_error("f failed at t > 0.5");
      yd[0] = -y[0];
      return 0;
    });
    thrower->reinit(0, y0);
    CHECK_THROWS_AS(
        [&] {
          while (thrower->t() < 1) thrower->step(1);
        }(),
        std::domain_error);
    // A derivative that is NaN from t = 0.5 on: no step can pass, the run fails with a
    // SolverError (not an endless loop, not a NaN state).
    auto nan = makeIntegrator(m, o, [](double t, const double* y, double* yd) {
      yd[0] = t > 0.5 ? std::nan("") : -y[0];
      return 0;
    });
    nan->reinit(0, y0);
    CHECK_THROWS_AS(
        [&] {
          while (nan->t() < 1) nan->step(1);
        }(),
        SolverError);
    CHECK(std::isfinite(nan->y()[0]));
    CHECK(nan->t() <= 0.5 + 1e-3);
  }
}
