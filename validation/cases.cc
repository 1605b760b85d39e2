#include "validation/cases.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <numeric>
#include <sstream>

#include "scenarios/model_file.h"
#include "validation/support.h"

namespace fetalsim::validation {

using dynamics::MemorySink;
using dynamics::Simulation;
using scenarios::Scenario;

namespace {

// Times at which the pin's rate u crosses zero, located by bisection on CVODE's interpolant
// (its error is of the order of the tolerance, far below the bisection's 1e-15 s).
std::vector<double> rateZeroCrossings(const std::string& rtol, double duration) {
  MemoryRun mr("body", "validation/pendulum.toml", {"solver.rtol=" + rtol, "solver.atol=1e-14", "run.duration=" + fmt("%.17g", duration),
                             "output.checkpoint_interval=0"});
  const Simulation& sim = *mr.sim;
  std::vector<double> crossings, y(mr.model.engine->stateSize());
  const std::size_t iu = mr.model.engine->uSlice().offset;
  double t_prev = 0, u_prev = sim.y()[iu];
  bool started = false;  // the release is at u = 0 exactly: skip it
  mr.run([&](double t, double) {
    const double u = sim.y()[iu];
    if (started && ((u_prev < 0) != (u < 0)) && u != 0) {
      double a = t_prev, b = t;
      for (int it = 0; it < 200 && b - a > 1e-15 * std::max(1.0, b); ++it) {
        const double m = 0.5 * (a + b);
        sim.interpolate(m, 0, y.data());
        if ((y[iu] < 0) == (u_prev < 0)) a = m; else b = m;
      }
      crossings.push_back(0.5 * (a + b));
    }
    started = started || u != 0;
    t_prev = t;
    u_prev = u;
  });
  return crossings;
}

// Period from the zero crossings of the rate: they fall every half period.
double measuredPeriod(const std::string& rtol, double T_exact) {
  const auto c = rateZeroCrossings(rtol, 3.2 * T_exact);
  if (c.size() < 2) return 0;
  return 2.0 * c.back() / static_cast<double>(c.size());
}

// The pendulum of models/validation/pendulum.toml: length |com|, gravity |g|, amplitude the
// initial angle (read from the model, so that the reference follows the file).
struct PendulumModel {
  double length, gravity, amplitude;
};
PendulumModel pendulumModel() {
  const auto md = scenarios::readModelFile(modelDir() + "/validation/pendulum.toml");
  const dynamics::Segment& s = md.body.segments.at(0);
  return {s.com.norm(), md.body.gravity.norm(), s.initial_angles[0]};
}

double pendulumTexact() {
  const PendulumModel p = pendulumModel();
  return pendulumPeriodExact(p.length, p.gravity, p.amplitude);
}

std::vector<CheckResult> pendulumPeriod() {
  const double T = pendulumTexact();
  return {check("pendulum_period", "period [s]", measuredPeriod("1e-12", T), T, 1e-8, true,
                "exact 4K(sin(θ0/2))/ω0 for models/validation/pendulum.toml (θ0 = " +
                    fmt("%g°", pendulumModel().amplitude * 180 / M_PI) + "); rtol 1e-12")};
}

std::vector<CheckResult> pendulumConvergence() {
  const double T = pendulumTexact();
  const char* rtols[] = {"1e-4", "1e-5", "1e-6", "1e-7", "1e-8", "1e-9", "1e-10"};
  std::vector<double> lx, ly;
  std::ostringstream errs;
  for (const char* rt : rtols) {
    const double e = std::abs(measuredPeriod(rt, T) - T) / T;
    lx.push_back(std::log10(std::atof(rt)));
    ly.push_back(std::log10(std::max(e, 1e-17)));
    errs << rt << ":" << fmt("%.1e", e) << " ";
  }
  // Least-squares slope of log(error) against log(rtol).
  const double mx = std::accumulate(lx.begin(), lx.end(), 0.0) / lx.size();
  const double my = std::accumulate(ly.begin(), ly.end(), 0.0) / ly.size();
  double sxy = 0, sxx = 0;
  for (std::size_t i = 0; i < lx.size(); ++i) {
    sxy += (lx[i] - mx) * (ly[i] - my);
    sxx += (lx[i] - mx) * (lx[i] - mx);
  }
  const double slope = sxy / sxx;
  CheckResult r;
  r.name = "pendulum_convergence";
  r.quantity = "slope d log(err)/d log(rtol)";
  r.measured = slope;
  r.expected = 1.0;
  r.tolerance = 0.3;
  r.comparison = "abs err <=";
  // What the case names: the error falls as rtol tightens. Adams' error is proportional to
  // rtol only on average (one decade can take it up: 1e-7 → 1e-8 does here), so it is checked
  // over every two decades (each error below the one at 100 times the rtol), and the fitted
  // slope is 1 within 0.3.
  bool falls = true;
  for (std::size_t i = 2; i < ly.size(); ++i) falls = falls && ly[i] < ly[i - 2];
  r.pass = std::abs(slope - 1.0) <= r.tolerance && falls;
  r.detail = "period error per rtol: " + errs.str() + (falls ? "; falls over every two decades" : "; does NOT fall over every two decades");
  return {r};
}

std::vector<CheckResult> chainEnergy() {
  MemoryRun mr("body", "validation/chain_free.toml", {"solver.rtol=1e-10", "solver.atol=1e-12", "run.duration=10",
                          "output.checkpoint_interval=0", "output.energy.rate=200", "output.q.rate=0",
                          "output.u.rate=0"});
  mr.run();
  const MemorySink& sink = *mr.sink;
  const std::size_t g_energy = mr.model.engine->findGroup("energy");
  const dynamics::OutputGroupSpec& energy = mr.model.engine->outputGroups()[g_energy];
  const std::size_t c_total = energy.findColumn("total"), c_kin = energy.findColumn("kinetic");
  const double E0 = sink.at(g_energy, 0, c_total);
  // Scale: the energy above the chain at rest hanging straight down (what can move): the
  // potential of the identity posture of a chain built along -z under gravity -z.
  const dynamics::Multibody& body = mr.model.engine->multibody();
  const std::size_t n = body.segments();
  std::vector<double> q(body.nq(), 0.0);
  for (std::size_t i = 0; i < n; ++i) q[4 * i] = 1.0;  // every ball joint at the identity
  dynamics::BodyKinematics kin;
  kin.resize(n);
  auto scratch = body.makeScratch();
  body.setPositions(*scratch, 0.0, q.data(), kin);
  const double E_min = body.gravityPotential(kin);
  const double scale = E0 - E_min;
  double drift = 0, ke_max = 0;
  for (std::size_t r = 0; r < sink.times(g_energy).size(); ++r) {
    drift = std::max(drift, std::abs(sink.at(g_energy, r, c_total) - E0));
    ke_max = std::max(ke_max, sink.at(g_energy, r, c_kin));
  }
  CheckResult r;
  r.name = "chain_energy";
  r.quantity = "max |E(t) - E(0)| / (E(0) - E_rest)";
  r.measured = drift / scale;
  r.expected = 0;
  r.tolerance = 1e-8;
  r.comparison = "abs err <=";
  r.pass = r.measured <= r.tolerance && ke_max > 0.1 * scale;
  r.detail = std::to_string(n) + " cylinders on ball joints (models/validation/chain_free.toml), gravity, 10 s at rtol 1e-10; E(0) - E_rest = " +
             fmt("%.4g J", scale) + ", peak kinetic " + fmt("%.4g J", ke_max) + ", " +
             std::to_string(mr.sim->stats().steps) + " steps";
  return {r};
}

std::vector<CheckResult> delayEquation() {
  MemoryRun mr("delay_equation", "", {"solver.rtol=1e-12", "solver.atol=1e-14", "solver.max_step=0.01",
                                   "solver.breakpoint_order=6", "run.duration=5", "output.checkpoint_interval=0",
                                   "output.dde.rate=10"});
  mr.run();
  const MemorySink& sink = *mr.sink;
  const double z5 = mr.sim->y()[0], exact = delayEquationExact(5.0);
  const std::size_t g_dde = mr.model.engine->findGroup("dde");
  double worst = 0;
  for (std::size_t r = 0; r < sink.times(g_dde).size(); ++r)
    worst = std::max(worst, std::abs(sink.at(g_dde, r, 0) - delayEquationExact(sink.times(g_dde)[r])));
  CheckResult r;
  r.name = "delay_equation";
  r.quantity = "z(5)";
  r.measured = z5;
  r.expected = exact;
  r.tolerance = 1e-8;
  r.comparison = "abs err <=";
  r.pass = std::abs(z5 - exact) <= r.tolerance && worst <= r.tolerance;
  r.detail = "y' = -y(t-1), y = 1 for t <= 0: piecewise polynomial solution; max error over t = 0..5 "
             "at 10 Hz " + fmt("%.2e", worst) + "; rtol 1e-12, max step 0.01 s";
  return {r};
}

std::vector<CheckResult> delayedFeedback() {
  MemoryRun mr("delayed_feedback", "validation/oscillator.toml", {"solver.rtol=1e-12", "solver.atol=1e-14", "run.duration=5",
                                     "output.checkpoint_interval=0", "output.dde.rate=100"});
  mr.run();
  const Scenario& sc = mr.scenario;
  const MemorySink& sink = *mr.sink;
  // The oscillator of models/validation/oscillator.toml: spring k, point mass m at radius r,
  // released at angle 0 with rate A·ω.
  const dynamics::Segment& seg = mr.model.engine->multibody().description().segments.at(0);
  const double k = seg.springs.at(0).stiffness, m = seg.mass, rr = seg.com.norm();
  const double w = std::sqrt(k / (m * rr * rr));
  const double A = seg.initial_speeds[0] / w, D = sc.number("feedback.delay"), g = sc.number("feedback.gain");
  // angle(t) = A sin(ωt) for t >= 0 and 0 before (its history), so
  // z(t) = g ∫_0^t angle(s - D) ds = g A (1 - cos(ω(t - D))) / ω for t >= D, 0 before.
  auto z_exact = [&](double t) { return t <= D ? 0.0 : g * A * (1 - std::cos(w * (t - D))) / w; };
  const std::size_t g_dde = mr.model.engine->findGroup("dde");
  double worst = 0;
  for (std::size_t r = 0; r < sink.times(g_dde).size(); ++r)
    worst = std::max(worst, std::abs(sink.at(g_dde, r, 0) - z_exact(sink.times(g_dde)[r])));
  CheckResult r;
  r.name = "delayed_feedback";
  r.quantity = "max |z(t) - z_exact(t)|";
  r.measured = worst;
  r.expected = 0;
  r.tolerance = 1e-8;
  r.comparison = "abs err <=";
  r.pass = worst <= r.tolerance && sink.times(g_dde).size() == 501;
  r.detail = "pin oscillator (Simbody) angle A sin(ωt), ω = " + fmt("%.3g", w) + " rad/s, fed through a " +
             fmt("%g s", D) + " delay line into dz/dt = g·angle(t - D); by hand g A (1 - cos ω(t - D))/ω";
  return {r};
}

}  // namespace

double pendulumPeriodExact(double length, double gravity, double amplitude) {
  // T = 4 K(k) / ω0 with k = sin(θ0/2), K(k) = π / (2 AGM(1, sqrt(1 - k²))).
  const double k = std::sin(amplitude / 2);
  double a = 1.0, b = std::sqrt(1 - k * k);
  for (int i = 0; i < 60 && std::abs(a - b) > 1e-16 * a; ++i) {
    const double an = 0.5 * (a + b);
    b = std::sqrt(a * b);
    a = an;
  }
  const double K = M_PI / (2 * a);
  return 4 * K / std::sqrt(gravity / length);
}

double delayEquationExact(double t) {
  // On [n-1, n]: y(t) = Σ_{k=0}^{n} (-1)^k (t - (k-1))^k / k!
  if (t <= 0) return 1.0;
  const int n = static_cast<int>(std::ceil(t));
  double sum = 0, fact = 1;
  for (int k = 0; k <= n; ++k) {
    if (k > 0) fact *= k;
    sum += ((k % 2) ? -1.0 : 1.0) * std::pow(t - (k - 1), k) / fact;
  }
  return sum;
}

const std::vector<Case>& cases() {
  static const std::vector<Case> all = [] {
    std::vector<Case> c = {
      {"pendulum_period", "period of a 150° pendulum against the elliptic-integral value", pendulumPeriod},
      {"chain_energy", "energy drift of a passive 5-segment ball-joint chain over 10 s", chainEnergy},
      {"pendulum_convergence", "period error falls with rtol: over every two decades, and its fitted slope", pendulumConvergence},
      {"delay_equation", "y' = -y(t-1) against its piecewise-polynomial solution", delayEquation},
      {"delayed_feedback", "a Simbody joint angle through a delay line, against the hand-computed signal",
       delayedFeedback},
    };
    for (auto& k : kernelCases()) c.push_back(std::move(k));
    return c;
  }();
  return all;
}

bool runCases(const std::vector<std::string>& names, std::FILE* out) {
  std::vector<const Case*> chosen;
  for (const auto& n : names) {
    auto it = std::find_if(cases().begin(), cases().end(), [&](const Case& c) { return c.name == n; });
    if (it == cases().end()) throw scenarios::InputError("validate: unknown case '" + n + "' (see --list)");
    chosen.push_back(&*it);
  }
  if (names.empty())
    for (const auto& c : cases()) chosen.push_back(&c);
  bool all = true;
  int passed = 0, failed = 0;
  std::fprintf(out, "%-22s %-38s %-22s %-22s %-20s %s\n", "case", "quantity", "measured", "expected",
               "tolerance", "result");
  for (const Case* c : chosen) {
    const auto t0 = std::chrono::steady_clock::now();
    const auto results = c->run();
    const double secs = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    for (const auto& r : results) {
      // The case column is the case's name, the one `validate NAME` takes (a case may give
      // several rows, each with its own quantity).
      std::fprintf(out, "%-22s %-38s %-22.15g %-22.15g %-10s %-9.2g %s (%.2f s)\n", c->name.c_str(),
                   r.quantity.c_str(), r.measured, r.expected, r.comparison.c_str(), r.tolerance,
                   r.pass ? "PASS" : "FAIL", secs);
      std::fprintf(out, "    %s\n", r.detail.c_str());
      all = all && r.pass;
      (r.pass ? passed : failed) += 1;
    }
  }
  std::fprintf(out, "validate: %d passed, %d failed\n", passed, failed);
  return all;
}

}  // namespace fetalsim::validation
