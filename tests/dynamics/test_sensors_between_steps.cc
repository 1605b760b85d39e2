// The skin's sensors integrated between steps (skin.sensors = between_steps; dynamics/skin_block.h):
// (a) the physics does not depend on the sensor layout, bit for bit, and does with the sensors
//     in the solver (so the test can fail);
// (b) the block's exact first-order-hold filters against a fine-step reference of the Merkel
//     and IN equations the solver integrates, for a ramp and a sine drive;
// (c) a run resumed from a checkpoint continues bit for bit.
#include <doctest/doctest.h>

#include <cmath>
#include <cstring>
#include <functional>
#include <limits>
#include <random>
#include <vector>

#include "contact/merkel.h"
#include "contact/skin.h"
#include "dynamics/memory_sink.h"
#include "dynamics/simulation.h"
#include "dynamics/skin_block.h"
#include "neuro/spinal_neuron.h"
#include "scenarios/models.h"

using namespace fetalsim;
using namespace fetalsim::dynamics;

namespace {
// The one-joint model with `layout`, the settings of scenarios/simple_uneven.toml and `sets`.
scenarios::CompiledModel simple(const std::string& layout, const std::vector<std::string>& sets) {
  auto sc = scenarios::Scenario::fromString(
      "[model]\nfile = \"" + std::string(FETALSIM_MODEL_DIR) + "/simple/" + layout + ".toml\"\n"
      "[neuro]\ni_tonic = 1.0\ntendon_organ_units = \"nA\"\n"
      "[solver]\nmethod = \"adams\"\niteration = \"newton\"\nlinear_solver = \"spgmr\"\nrtol = 1e-6\natol = 1e-8\n",
      "test");
  for (const auto& s : sets) sc.set(s);
  return scenarios::compile(sc);
}

struct Run {
  scenarios::CompiledModel cm;
  std::vector<double> y, d;
  std::vector<double> q, u, skin;  // sampled rows, concatenated
  long steps = 0;
};

std::vector<double> rows(const MemorySink& sink, const Engine& e, const std::string& group) {
  const std::size_t g = e.findGroup(group), w = e.outputGroups()[g].width();
  std::vector<double> out;
  for (std::size_t r = 0; r < sink.times(g).size(); ++r)
    for (std::size_t c = 0; c < w; ++c) out.push_back(sink.at(g, r, c));
  return out;
}

Run run(const std::string& layout, const std::vector<std::string>& sets) {
  Run r{simple(layout, sets), {}, {}, {}, {}, {}, 0};
  Simulation sim(*r.cm.engine, r.cm.settings, 1);
  MemorySink sink(r.cm.engine->outputGroups());
  sim.start();
  sim.run(sink, "");
  r.y = sim.y();
  r.d = sim.discrete();
  r.steps = sim.stats().steps;
  r.q = rows(sink, *r.cm.engine, "q");
  r.u = rows(sink, *r.cm.engine, "u");
  r.skin = rows(sink, *r.cm.engine, "skin");
  return r;
}

bool sameBits(const std::vector<double>& a, const std::vector<double>& b) {
  return a.size() == b.size() && (a.empty() || std::memcmp(a.data(), b.data(), a.size() * sizeof(double)) == 0);
}

// Sensing that feeds nothing: no tactile gains, frozen weights; samples of q, u at 1 kHz.
const std::vector<std::string> kDeaf = {"run.duration=1.5", "neuro.g_alpha=0", "neuro.g_no=0", "learning.enabled=false",
                                        "output.q.rate=1000", "output.u.rate=1000", "output.skin.rate=100"};
std::vector<std::string> with(std::vector<std::string> v, const std::string& s) {
  v.push_back(s);
  return v;
}
}  // namespace

TEST_CASE("sensors between steps: the one-joint model moves the same with either layout, bit for bit") {
  const Run uni = run("uniform", with(kDeaf, "skin.sensors=between_steps"));
  const Run une = run("uneven", with(kDeaf, "skin.sensors=between_steps"));
  REQUIRE(uni.y.size() == une.y.size());
  CHECK(uni.q.size() > 1000);
  CHECK(sameBits(uni.q, une.q));
  CHECK(sameBits(uni.u, une.u));
  CHECK(sameBits(uni.y, une.y));  // every state CVODE integrates: mechanics, muscles, circuit
  CHECK(uni.steps == une.steps);
  // Not vacuous: the two layouts feel different things, and the link moves.
  CHECK_FALSE(sameBits(uni.skin, une.skin));
  double moved = 0;
  for (double v : uni.u) moved = std::max(moved, std::abs(v));
  CHECK(moved > 0.1);

  // With the sensors under the solver's error control, the layouts steer the step size.
  const Run uni_s = run("uniform", with(kDeaf, "skin.sensors=solver"));
  const Run une_s = run("uneven", with(kDeaf, "skin.sensors=solver"));
  CHECK_FALSE(sameBits(uni_s.q, une_s.q));
  CHECK(uni_s.steps != une_s.steps);
}

TEST_CASE("sensors between steps: the Merkel and IN outputs follow the solver's to its tolerance") {
  // The same model with the tactile pathways live (default gains, learning on): over 1 s the
  // sampled sensor states of the two modes agree to 6e-3 (measured), about the solver mode's
  // own error against a tight reference (4e-3 in x, 1.3e-2 in the IN outputs; docs/choices.md).
  const Run a = run("uneven", {"run.duration=1.0", "output.skin.rate=1000"});
  const Run b = run("uneven", {"run.duration=1.0", "output.skin.rate=1000", "skin.sensors=between_steps"});
  REQUIRE(a.skin.size() == b.skin.size());
  double err = 0, peak = 0;
  for (std::size_t i = 0; i < a.skin.size(); ++i) {
    err = std::max(err, std::abs(a.skin[i] - b.skin[i]));
    peak = std::max(peak, std::abs(a.skin[i]));
  }
  CHECK(peak > 0.1);  // they feel something
  MESSAGE("max abs difference of the sensor states between the modes over 1 s: " << err);
  CHECK(err < 0.02);
}

namespace {
// A skin with one tactile point whose drive the test prescribes: its sense sets the block's
// workspace by hand, as sense() would, to the pressure whose Merkel drive is s(t).
struct OnePoint : StepSense {
  SkinBlock block;
  std::unique_ptr<BlockWorkspace> ws;
  std::vector<double> z;
  std::function<double(double)> s;
  EvalContext c;
  long senses = 0;
  double last = -1;
  OnePoint(SkinParams p, std::function<double(double)> drive)
      : block(std::move(p)), ws(block.makeWorkspace()), z(block.stepStateSize()), s(std::move(drive)) {
    block.initialStepState(z.data());
  }
  const EvalContext& at(double t) override {
    const double ph = block.params().merkel.p_half, st = s(t);
    static_cast<SkinWorkspace&>(*ws).p_point[0] = ph * st / (1.0 - st);
    c.workspace = ws.get();
    c.step_state = z.data();
    if (t != last) ++senses;  // a sense asked for again at the same time is the engine's cached one
    last = t;
    return c;
  }
};

SkinParams onePointSkin(int refine) {
  SkinParams p;
  p.sensors = SensorIntegration::BetweenSteps;
  p.sensor_refine = refine;
  SkinPart part;
  part.segment = 0;
  part.mesh = contact::cylinderSkin(0.025, 0.1, 12, 5, 3);
  contact::TactilePoint tp;
  tp.position = Eigen::Vector3d(0.025, 0.0, 0.05);
  part.points.push_back(tp);
  contact::attachToFaces(part.mesh, part.points);
  p.parts.push_back(part);
  return p;
}

// The Merkel and IN equations as the solver integrates them (contact/merkel.h,
// neuro/spinal_neuron.h), by classical RK4 with step about dt; z = (x, w1, w2).
void rk4(const contact::MerkelParams& m, const std::function<double(double)>& s, double t0, double t1, double dt,
         double* z) {
  auto f = [&](double t, const double* a, double* d) {
    d[0] = contact::merkelDot(m, s(t), a[0]);
    neuro::spinalNeuronDot(neuro::clip01(a[0]), a + 1, d + 1);
  };
  const int n = std::max(1, static_cast<int>(std::ceil((t1 - t0) / dt - 1e-9)));
  const double h = (t1 - t0) / n;
  for (int i = 0; i < n; ++i) {
    const double t = t0 + i * h;
    double k1[3], k2[3], k3[3], k4[3], a[3];
    f(t, z, k1);
    for (int j = 0; j < 3; ++j) a[j] = z[j] + 0.5 * h * k1[j];
    f(t + 0.5 * h, a, k2);
    for (int j = 0; j < 3; ++j) a[j] = z[j] + 0.5 * h * k2[j];
    f(t + 0.5 * h, a, k3);
    for (int j = 0; j < 3; ++j) a[j] = z[j] + h * k3[j];
    f(t + h, a, k4);
    for (int j = 0; j < 3; ++j) z[j] += h / 6.0 * (k1[j] + 2 * k2[j] + 2 * k3[j] + k4[j]);
  }
}

struct HoldResult {
  double err = 0;     // max abs error of x, w1, w2 at the steps' ends and mid-step samples
  double in_err = 0;  // of the IN output at the steps' ends
  long senses = 0;    // by the steps' advances
};

// The between-step states advanced with steps h over [0, T] (and sampled mid-step, after each
// step as the simulation does) against the reference, for drive s(t).
HoldResult holdError(const std::function<double(double)>& s, double h, double T, int refine) {
  OnePoint sk(onePointSkin(refine), s);
  const contact::MerkelParams& m = sk.block.params().merkel;
  sk.block.advanceStepState(sk, 0.0, sk.z.data());
  double ref[3] = {0, 0, 0};
  HoldResult r;
  double t = 0;
  const int n = static_cast<int>(std::lround(T / h));
  for (int i = 1; i <= n; ++i) {
    const double t1 = i * h;
    double mid[3] = {ref[0], ref[1], ref[2]};
    const double tm = t + 0.37 * h;
    rk4(m, s, t, tm, 1e-6, mid);
    rk4(m, s, t, t1, 1e-6, ref);
    const long before = sk.senses;
    sk.block.advanceStepState(sk, t1, sk.z.data());
    r.senses += sk.senses - before;
    double row[3];
    sk.block.sampleStepState(sk, tm, sk.z.data(), row);
    for (int j = 0; j < 3; ++j) r.err = std::max(r.err, std::abs(row[j] - mid[j]));
    // The state at the step's end, also as a sample (equal bit for bit) and as signals.
    const double* cur = sk.z.data() + 2 + 4;
    sk.block.sampleStepState(sk, t1, sk.z.data(), row);
    CHECK(std::memcmp(row, cur, sizeof row) == 0);
    double values[2], slopes[2];
    sk.block.signals(sk.at(t1), nullptr, nullptr, values, slopes);
    CHECK(values[0] == cur[0]);
    CHECK(slopes[0] == doctest::Approx(contact::merkelDot(m, s(t1), cur[0])).epsilon(1e-12));
    for (int j = 0; j < 3; ++j) r.err = std::max(r.err, std::abs(cur[j] - ref[j]));
    r.in_err = std::max(r.in_err, std::abs(values[1] - neuro::spinalNeuronOutput(neuro::clip01(ref[0]), ref + 1)));
    t = t1;
  }
  return r;
}
}  // namespace

TEST_CASE("sensors between steps: exact for a ramp drive, second order for a sine") {
  // A ramp is linear over every step: the hold is exact, up to rounding (and the reference's
  // RK4 error, below 1e-12 at dt = 1 µs). One piece per step (sensor_refine = 0).
  auto ramp = [](double t) { return 0.9 * t / 0.3; };
  const HoldResult r = holdError(ramp, 1e-3, 0.3, 0);
  CHECK(r.err < 1e-11);
  CHECK(r.in_err < 1e-11);
  CHECK(holdError(ramp, 4.7e-3, 0.3, 0).err < 1e-11);  // T not a multiple of h
  // A 5 Hz sine: the hold's error is at most (h²/8)·max|s''| (the filters' impulse responses
  // from s to x and w1 are positive with gain 1), here 4.9e-5 at h = 1 ms, and a quarter of it
  // at half the step; the IN output adds its direct term (≤ 1.8 times, measured 1.0).
  const double w = 2 * M_PI * 5.0;
  auto sine = [w](double t) { return 0.5 + 0.4 * std::sin(w * t); };
  const double bound = 1e-6 / 8 * 0.4 * w * w;
  const HoldResult e1 = holdError(sine, 1e-3, 0.6, 0), e2 = holdError(sine, 0.5e-3, 0.6, 0);
  MESSAGE("sine, one piece per step: error " << e1.err << " at h = 1 ms, " << e2.err << " at 0.5 ms, IN "
                                             << e1.in_err << ", bound " << bound);
  CHECK(e1.err < bound);
  CHECK(e1.in_err < 1.8 * bound);
  CHECK(e1.err > 1e-3 * bound);  // the reference can tell
  CHECK(e2.err / e1.err == doctest::Approx(0.25).epsilon(0.1));
  // With the midpoint sensed (the default), every step is two pieces: a quarter again.
  const HoldResult e3 = holdError(sine, 1e-3, 0.6, 10);
  CHECK(e3.err / e1.err == doctest::Approx(0.25).epsilon(0.1));
  CHECK(e3.senses == 2 * 600);  // per step: the end, the midpoint
}

TEST_CASE("sensors between steps: halving finds a contact onset inside a step") {
  // A drive with a kink, as at a wall-contact onset (the pressure starts from zero with a
  // finite slope, MODEL.md §2): 0 until 2.3 ms into a 1 ms step grid, then saturating fast.
  auto onset = [](double t) {
    const double p = std::max(0.0, t - 0.0123) * 7e5 * 0.1;  // E·δ̇·t, Pa
    return p / (p + 20.0);
  };
  const HoldResult plain = holdError(onset, 1e-3, 0.03, 0);
  const HoldResult fine = holdError(onset, 1e-3, 0.03, 10);
  MESSAGE("contact onset: error " << plain.err << " in one piece per step, " << fine.err << " halved (IN "
                                  << plain.in_err << ", " << fine.in_err << "), " << fine.senses << " senses");
  CHECK(plain.err > 5e-3);   // a step across the onset misses it
  CHECK(fine.err < 1e-3);    // halving: within sensor_tol
  CHECK(fine.in_err < 1e-3);
  CHECK(fine.err < plain.err / 50);
  CHECK(fine.senses < 2 * 30 + 120);  // only the steps near the onset are cut finer
}

namespace {
// A skin of one point per part (cylinders side by side, each its own segment) whose drives the
// test prescribes, per point: a sense writes the pressures of the points the block's sense mask
// names and NaN into the others', so that a drive read where it was not sensed shows.
struct PartsSense : StepSense {
  SkinBlock block;
  std::unique_ptr<BlockWorkspace> ws;
  std::vector<double> z;
  std::vector<std::function<double(double)>> s;
  std::vector<long> senses;  // per point: the senses that read it
  EvalContext c;
  double last = -1;
  PartsSense(SkinParams p, std::vector<std::function<double(double)>> drives)
      : block(std::move(p)), ws(block.makeWorkspace()), z(block.stepStateSize()), s(std::move(drives)),
        senses(s.size(), 0) {
    block.initialStepState(z.data());
  }
  const EvalContext& at(double t) override {
    c.workspace = ws.get();
    c.step_state = z.data();
    if (t == last) return c;  // a sense asked for again at the same time is the engine's cached one
    last = t;
    SkinWorkspace& w = static_cast<SkinWorkspace&>(*ws);
    const double ph = block.params().merkel.p_half;
    for (std::size_t pi = 0; pi < s.size(); ++pi) {
      if (!w.sense_all && !(w.sense_point[pi] && w.sense_part[pi])) {
        w.p_point[pi] = std::numeric_limits<double>::quiet_NaN();
        continue;
      }
      const double st = s[pi](t);
      w.p_point[pi] = ph * st / (1.0 - st);
      ++senses[pi];
    }
    return c;
  }
};
}  // namespace

TEST_CASE("sensors between steps: each point's pieces are its own") {
  // Two points (in two parts): one feels a contact onset inside a step, the other a smooth drive
  // whose midpoint deviation stays below sensor_tol. The onset's point is cut as if alone; the
  // smooth one is
  // sensed at the steps' ends and first midpoints only (its drive read nowhere else: NaN there)
  // and is held to the first-order hold's accuracy over the halves.
  SkinParams p = onePointSkin(10);
  SkinPart second = p.parts[0];
  second.segment = 1;
  p.parts.push_back(second);
  auto onset = [](double t) {
    const double pr = std::max(0.0, t - 0.0123) * 7e5 * 0.1;
    return pr / (pr + 20.0);
  };
  const double w = 2 * M_PI * 5.0;
  auto sine = [w](double t) { return 0.5 + 0.4 * std::sin(w * t); };
  PartsSense sk(p, {onset, sine});
  const contact::MerkelParams& m = sk.block.params().merkel;
  sk.block.advanceStepState(sk, 0.0, sk.z.data());
  double ref0[3] = {0, 0, 0}, ref1[3] = {0, 0, 0}, err0 = 0, err1 = 0;
  const double h = 1e-3;
  const int n = 30;
  for (int i = 1; i <= n; ++i) {
    rk4(m, onset, (i - 1) * h, i * h, 1e-6, ref0);
    rk4(m, sine, (i - 1) * h, i * h, 1e-6, ref1);
    sk.block.advanceStepState(sk, i * h, sk.z.data());
    const double* cur = sk.z.data() + 2 + 2 * 4;  // the points' (x, w1, w2, drive) at the step's end
    for (int j = 0; j < 3; ++j) {
      err0 = std::max(err0, std::abs(cur[j] - ref0[j]));
      err1 = std::max(err1, std::abs(cur[4 + j] - ref1[j]));
    }
  }
  MESSAGE("two parts: errors " << err0 << " (onset) and " << err1 << " (smooth); senses " << sk.senses[0] << ", "
                               << sk.senses[1]);
  CHECK(err0 < 1e-3);  // as the onset alone (the halving's test above)
  const double bound = (h / 2) * (h / 2) / 8 * 0.4 * w * w;  // two pieces per step
  CHECK(err1 < bound);
  CHECK(err1 > 1e-3 * bound);  // a NaN would fail both
  CHECK(sk.senses[1] == 1 + 2 * n);  // t = 0, then each step's end and midpoint
  CHECK(sk.senses[0] > sk.senses[1] + 20);  // the onset's part cut deeper
}

TEST_CASE("sensors between steps: a run resumed from a checkpoint continues bit for bit") {
  const std::vector<std::string> sets = {"skin.sensors=between_steps", "output.checkpoint_interval=0.2",
                                         "output.skin.rate=1000"};
  auto full_cm = simple("uneven", with(sets, "run.duration=0.4"));
  Simulation full(*full_cm.engine, full_cm.settings, 3);
  MemorySink s_full(full_cm.engine->outputGroups());
  full.start();
  full.run(s_full, "");
  auto half_cm = simple("uneven", with(sets, "run.duration=0.2"));
  Simulation half(*half_cm.engine, half_cm.settings, 3);
  MemorySink s_part(half_cm.engine->outputGroups());
  half.start();
  half.run(s_part, "");
  Simulation rest(*full_cm.engine, full_cm.settings, 3);
  rest.restore(half.checkpoint(s_part), s_part);
  rest.run(s_part, "");
  CHECK(sameBits(full.y(), rest.y()));
  CHECK(sameBits(full.discrete(), rest.discrete()));  // weights and the sensors' states
  CHECK(full.stats().steps == rest.stats().steps);
  const Engine& e = *full_cm.engine;
  CHECK(sameBits(rows(s_full, e, "skin"), rows(s_part, e, "skin")));
  CHECK(sameBits(rows(s_full, e, "q"), rows(s_part, e, "q")));
}

TEST_CASE("sensors between steps: the touch groups carry the between-step Merkel outputs") {
  // touch (per point pressure and Merkel output) and touch_regions at the samples of the skin
  // group (the between-step states, merkel_k first of each point's three).
  const auto cm = simple("uneven", {"skin.sensors=between_steps", "run.duration=0.6", "output.skin.rate=100",
                                    "output.touch.rate=100", "output.touch_regions.rate=100"});
  Simulation sim(*cm.engine, cm.settings, 1);
  MemorySink sink(cm.engine->outputGroups());
  sim.start();
  sim.run(sink, "");
  const Engine& e = *cm.engine;
  const std::vector<double> skin = rows(sink, e, "skin"), touch = rows(sink, e, "touch"), regions = rows(sink, e, "touch_regions");
  const std::size_t ws = e.outputGroups()[e.findGroup("skin")].width(), wt = e.outputGroups()[e.findGroup("touch")].width();
  const std::size_t K = wt / 2, off = ws - 3 * K;  // the skin group: CVODE states (none here), then 3 per point
  REQUIRE(skin.size() / ws == touch.size() / wt);
  REQUIRE(touch.size() / wt == 61);
  double largest = 0;
  for (std::size_t r = 0; r < touch.size() / wt; ++r)
    for (std::size_t k = 0; k < K; ++k) {
      CHECK(touch[r * wt + K + k] == skin[r * ws + off + 3 * k]);  // the same construction, bit for bit
      largest = std::max(largest, touch[r * wt + K + k]);
    }
  CHECK(largest > 0.1);  // the points do feel the wall
  for (double v : regions) CHECK(std::isfinite(v));
}

TEST_CASE("sensors between steps: read only through a delay") {
  // The engine refuses a zero-delay read of a signal advanced between steps.
  auto sc = scenarios::Scenario::fromString(
      "[model]\nfile = \"" + std::string(FETALSIM_MODEL_DIR) + "/simple/uneven.toml\"\n", "test");
  sc.set("skin.sensors=between_steps");
  sc.set("neuro.d_alpha=0.01");
  CHECK_NOTHROW(scenarios::compile(sc));
  Engine e(nullptr);
  SkinParams p = onePointSkin(10);
  e.addBlock(std::make_unique<SkinBlock>(p));
  struct Reader : OdeBlock {
    std::string name() const override { return "reader"; }
    std::size_t stateSize() const override { return 1; }
    std::vector<std::string> stateNames() const override { return {"z"}; }
    void initialState(std::mt19937_64&, double* y0) const override { y0[0] = 0; }
    std::vector<DelayedRead> delayedReads() const override { return {{"skin.merkel0", 0.0}}; }
    void derivatives(const EvalContext&, const double*, double* yd) const override { yd[0] = 0; }
  };
  e.addBlock(std::make_unique<Reader>());
  CHECK_THROWS_WITH_AS(e.finalize(), doctest::Contains("only through a delay"), std::invalid_argument);
}

namespace {
// The points' sense (SkinBlock::senseStepState, what the between-step advance reads) over
// random postures and speeds around the initial state of the model of scenario text `text`,
// against the pressure laws evaluated at each point in ground, term by term: the wall
// (Hunt-Crossley at the point's depth and radial speed), the fluid (the point's normal speed)
// and the self-contact (every other segment's signed distance grid that may touch it, brute
// force, no broad phase). The RHS's sense() never writes the points' pressures. Counts the
// postures' points with wall, fluid and self-contact pressure (so that the comparison is not
// vacuous).
struct TactileCounts {
  long compared = 0, wall = 0, fluid = 0, self = 0;
};
TactileCounts compareTactileSense(const std::string& text, int trials, double q_amp, double u_amp) {
  auto sc = scenarios::Scenario::fromString(text, "test");
  const scenarios::CompiledModel cm = scenarios::compile(sc);
  const Engine& e = *cm.engine;
  Workspace ws = e.makeWorkspace();
  std::mt19937_64 rng(7);
  std::vector<double> y0(e.stateSize()), y(e.stateSize()), ydot(e.stateSize()), d(e.discreteSize());
  e.initialState(rng, y0.data());
  e.initialDiscrete(rng, d.data());
  DelayBank bank = e.makeDelayBank(0.001);
  std::size_t b = e.numBlocks();
  for (std::size_t i = 0; i < e.numBlocks(); ++i)
    if (dynamic_cast<const SkinBlock*>(&e.block(i))) b = i;
  REQUIRE(b < e.numBlocks());
  const auto& skin = static_cast<const SkinBlock&>(e.block(b));
  REQUIRE(skin.betweenSteps());
  const SkinParams& sp = skin.params();
  auto& sws = static_cast<SkinWorkspace&>(*ws.blocks[b]);
  std::normal_distribution<double> n01(0.0, 1.0);
  const Slice qs = e.qSlice(), us = e.uSlice();
  const BodyKinematics& kin = ws.kinematics;
  TactileCounts c;
  for (int trial = 0; trial < trials; ++trial) {
    y = y0;
    const double s = (trial + 1.0) / trials;  // from near the initial posture to far from it
    for (std::size_t i = 0; i < qs.size; ++i) y[qs.offset + i] += s * q_amp * n01(rng);
    for (std::size_t i = 0; i < us.size; ++i) y[us.offset + i] += s * u_amp * n01(rng);
    e.normalize(y.data());
    std::fill(sws.p_point.begin(), sws.p_point.end(), -1.0);
    e.evaluate(0.0, y.data(), bank, d.data(), ws, ydot.data());  // kinematics and the RHS's sense
    for (double v : sws.p_point) REQUIRE(v == -1.0);  // the RHS left the points alone
    EvalContext ctx;
    ctx.t = 0.0;
    ctx.kinematics = &ws.kinematics;
    ctx.workspace = ws.blocks[b].get();
    skin.senseStepState(ctx, y.data() + e.blockSlice(b).offset);
    std::size_t k = 0;
    for (std::size_t pa = 0; pa < sp.parts.size(); ++pa) {
      const std::size_t sa = sp.parts[pa].segment;
      for (const contact::TactilePoint& pt : sp.parts[pa].points) {
        const Eigen::Vector3d x = kin.p_WB(sa) + kin.R_WB(sa) * pt.position, n = kin.R_WB(sa) * pt.normal;
        const Eigen::Vector3d vx = kin.pointVelocity(sa, x);
        const Eigen::Vector3d r = x - sp.wall_centre;
        const double wall = contact::wallPressure(sp.wall, r.norm(), r.dot(vx) / r.norm());
        const double fluid = contact::fluidPressure(sp.fluid, vx.dot(n));
        double self = 0;
        if (const contact::SelfContact* scn = skin.selfContact()) {
          for (const auto& [i, j] : scn->allowedPairs()) {
            if (static_cast<std::size_t>(i) != pa && static_cast<std::size_t>(j) != pa) continue;
            const std::size_t pb = static_cast<std::size_t>(i) == pa ? static_cast<std::size_t>(j) : static_cast<std::size_t>(i);
            const std::size_t sb = sp.parts[pb].segment;
            const Eigen::Vector3d xb = kin.R_WB(sb).transpose() * (x - kin.p_WB(sb));
            double g[3];
            const double phi = scn->grid(pb).query(xb.data(), g);
            if (!(phi < 0)) continue;
            const Eigen::Vector3d gw = kin.R_WB(sb) * Eigen::Vector3d(g[0], g[1], g[2]);
            const double delta_dot = -gw.dot(vx - kin.pointVelocity(sb, x));
            self += sp.self_contact_params.stiffness * -phi * std::max(0.0, 1.0 + sp.self_contact_params.damping * delta_dot);
          }
        }
        const double expect = fluid + wall + self;
        CHECK(sws.p_point[k] == doctest::Approx(expect).epsilon(1e-9).scale(1e-6));
        c.wall += wall > 0;
        c.fluid += fluid > 0;
        c.self += self > 0;
        ++k;
      }
    }
    REQUIRE(k == skin.points());
    ++c.compared;
  }
  return c;
}
}  // namespace

TEST_CASE("sensors between steps: each point reads the wall, fluid and self-contact at its own position, fetus") {
  const TactileCounts c = compareTactileSense(
      "[model]\nfile = \"" + std::string(FETALSIM_MODEL_DIR) + "/fetus/tpd.toml\"\n[skin]\nsensors = \"between_steps\"\n", 24,
      0.5, 3.0);
  MESSAGE("fetus: tactile points with wall ", c.wall, ", fluid ", c.fluid, ", self-contact ", c.self, " pressure");
  CHECK(c.compared == 24);
  CHECK(c.wall > 0);
  CHECK(c.fluid > 0);
  CHECK(c.self > 0);
}

TEST_CASE("sensors between steps: each point reads the wall and fluid at its own position, one joint") {
  const TactileCounts c = compareTactileSense(
      "[model]\nfile = \"" + std::string(FETALSIM_MODEL_DIR) + "/simple/uneven.toml\"\n[skin]\nsensors = \"between_steps\"\n",
      200, 1.5, 20.0);
  MESSAGE("one joint: tactile points with wall ", c.wall, ", fluid ", c.fluid, " pressure");
  CHECK(c.wall > 0);
  CHECK(c.fluid > 0);
}

TEST_CASE("an RHS evaluation skips the signals of a block that only exports them (unless one is read without a delay) and keeps its delayed reads while t and the history stay") {
  // An exporter (signalsOnlyExport) whose signal a reader takes through a delay: the RHS does
  // not ask it for its signals, the recording of the delay lines does. With a second reader
  // that takes the signal at once, the RHS asks for it too.
  struct Exporter : OdeBlock {
    int* calls;
    explicit Exporter(int* c) : calls(c) {}
    std::string name() const override { return "exporter"; }
    std::size_t stateSize() const override { return 1; }
    std::vector<std::string> stateNames() const override { return {"z"}; }
    void initialState(std::mt19937_64&, double* y0) const override { y0[0] = 0.5; }
    std::vector<std::string> signalNames() const override { return {"out"}; }
    bool signalsOnlyExport() const override { return true; }
    void signals(const EvalContext&, const double* y, const double*, double* values, double* slopes) const override {
      ++*calls;
      values[0] = y[0];
      if (slopes) slopes[0] = 0;
    }
    void derivatives(const EvalContext&, const double*, double* yd) const override { yd[0] = 0; }
  };
  struct Reader : OdeBlock {
    std::string nm;
    double delay;
    Reader(std::string n, double d) : nm(std::move(n)), delay(d) {}
    std::string name() const override { return nm; }
    std::size_t stateSize() const override { return 1; }
    std::vector<std::string> stateNames() const override { return {"z"}; }
    void initialState(std::mt19937_64&, double* y0) const override { y0[0] = 0; }
    std::vector<DelayedRead> delayedReads() const override { return {{"exporter.out", delay}}; }
    void derivatives(const EvalContext& ctx, const double*, double* yd) const override { yd[0] = ctx.delayed[0]; }
  };
  for (const bool immediate : {false, true}) {
    INFO("a reader without delay: " << immediate);
    int calls = 0;
    Engine e(nullptr);
    e.addBlock(std::make_unique<Exporter>(&calls));
    e.addBlock(std::make_unique<Reader>("late", 0.01));
    if (immediate) e.addBlock(std::make_unique<Reader>("now", 0.0));
    e.finalize();
    std::mt19937_64 rng(1);
    std::vector<double> y(e.stateSize()), ydot(e.stateSize()), d(e.discreteSize());
    e.initialState(rng, y.data());
    DelayBank bank = e.makeDelayBank(0.001);
    std::vector<double> zeros(e.numDelayedSignals(), 0.0), values(e.numDelayedSignals()), slopes(e.numDelayedSignals());
    bank.reset(0.0, zeros.data(), zeros.data());
    Workspace ws = e.makeWorkspace();
    e.evaluate(0.0, y.data(), bank, d.data(), ws, ydot.data());
    CHECK(calls == (immediate ? 1 : 0));
    if (immediate) CHECK(ydot[2] == 0.5);  // the reader without delay saw the current value
    CHECK(ydot[1] == 0.0);                 // the delayed reader the history's (zero)
    calls = 0;
    e.delayedSignals(0.0, y.data(), ydot.data(), bank, d.data(), ws, values.data(), slopes.data());
    CHECK(calls == 1);
    CHECK(values[0] == 0.5);  // recorded from signals()
    // The delayed reads are kept while t and the history stay: another state at the same t
    // reads the same history; a changed history (its version) is read again.
    const double one = 1.0, two = 2.0, zero = 0.0;
    bank.reset(0.0, &one, &zero);
    bank.push(0.02, &one, &zero);
    e.evaluate(0.02, y.data(), bank, d.data(), ws, ydot.data());
    CHECK(ydot[1] == 1.0);
    y[0] = 0.25;
    e.evaluate(0.02, y.data(), bank, d.data(), ws, ydot.data());
    CHECK(ydot[1] == 1.0);
    const std::uint64_t v = bank.version();
    bank.reset(0.0, &two, &zero);
    bank.push(0.02, &two, &zero);
    CHECK(bank.version() != v);
    e.evaluate(0.02, y.data(), bank, d.data(), ws, ydot.data());
    CHECK(ydot[1] == 2.0);
  }
}
