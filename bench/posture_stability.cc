// Is a scenario's initial state a stable rest? (prints figures; not a test.) At t = 0, with
// every state but q held (the muscles' activations, the circuit, the sensors, u = 0), the
// Jacobian J = ∂u̇/∂θ of the whole RHS's accelerations with respect to a small rotation θ about
// each generalized speed (q ⊕ θ·e_k through q̇ = N(q)·u, central differences). At rest the
// linearised body obeys θ̈ = J·θ: an eigenvalue λ of J with a positive real part is a mode that
// grows as e^(√λ·t) (e-folding time 1/√λ) until something nonlinear stops it; negative real
// eigenvalues are oscillatory modes (period 2π/√−λ). The muscles' forces enter at their held
// activations, so this is the posture's mechanics under the tone, without the reflexes.
//
// usage: posture_stability [scenario.toml] [--set key=value]... (default: the alive TPD fetus)
#include <Eigen/Eigenvalues>

#include <algorithm>
#include <cmath>
#include <complex>
#include <cstdio>
#include <string>
#include <vector>

#include "bench/bench_args.h"
#include "dynamics/simulation.h"
#include "scenarios/models.h"

using namespace fetalsim;

int main(int argc, char** argv) try {
  const bench::Args args = bench::parseArgs(argc, argv);
  scenarios::Scenario sc = scenarios::Scenario::fromFile(
      args.positional.empty() ? std::string(FETALSIM_SCENARIO_DIR) + "/fetus_alive_tpd.toml" : args.positional[0]);
  for (const auto& s : args.sets) sc.set(s);
  scenarios::CompiledModel cm = scenarios::compile(sc);
  const dynamics::Engine& e = *cm.engine;
  if (!e.hasMultibody()) throw std::runtime_error("the scenario has no body");
  std::printf("model: %s\n", cm.description.c_str());
  for (const auto& s : args.sets) std::printf("set: %s\n", s.c_str());
  if (!cm.report.empty()) std::printf("%s", cm.report.c_str());
  dynamics::Simulation sim(e, cm.settings, cm.seed);
  sim.start();
  const dynamics::Multibody& mb = e.multibody();
  const std::size_t nq = mb.nq(), nu = mb.nu();
  const std::vector<double> y0 = sim.y();
  const std::vector<double> d = sim.discrete();
  dynamics::Workspace ws = e.makeWorkspace();
  auto scratch = mb.makeScratch();
  std::vector<double> y(y0.size()), ydot(y0.size()), qdot(nq), unit(nu, 0.0);
  const auto names = mb.speedNames();
  // u̇ at q ⊕ h·e_k, every other state as at t = 0 (u = 0 there: the scenario starts at rest).
  const auto accel = [&](std::size_t k, double h, std::vector<double>& out) {
    y = y0;
    std::fill(unit.begin(), unit.end(), 0.0);
    unit[k] = 1.0;
    mb.multiplyByN(*scratch, 0.0, y0.data(), unit.data(), qdot.data());
    for (std::size_t i = 0; i < nq; ++i) y[i] = y0[i] + h * qdot[i];
    mb.normalizeQuaternions(y.data());
    e.evaluate(0.0, y.data(), sim.history(), d.data(), ws, ydot.data());
    out.assign(ydot.begin() + static_cast<long>(nq), ydot.begin() + static_cast<long>(nq + nu));
  };
  double u0 = 0;
  for (std::size_t i = 0; i < nu; ++i) u0 = std::max(u0, std::abs(y0[nq + i]));
  std::printf("initial |u| max %.3g rad/s\n", u0);
  if (u0 > 0) std::printf("not a start at rest: J below is the accelerations' q-derivative at the initial u\n");
  constexpr double h = 1e-6;  // rad
  Eigen::MatrixXd J(static_cast<Eigen::Index>(nu), static_cast<Eigen::Index>(nu));
  std::vector<double> ap, am;
  for (std::size_t k = 0; k < nu; ++k) {
    accel(k, h, ap);
    accel(k, -h, am);
    for (std::size_t i = 0; i < nu; ++i)
      J(static_cast<Eigen::Index>(i), static_cast<Eigen::Index>(k)) = (ap[i] - am[i]) / (2 * h);
  }
  Eigen::EigenSolver<Eigen::MatrixXd> es(J);
  std::vector<Eigen::Index> order(static_cast<std::size_t>(nu));
  for (Eigen::Index i = 0; i < static_cast<Eigen::Index>(nu); ++i) order[static_cast<std::size_t>(i)] = i;
  std::sort(order.begin(), order.end(), [&](Eigen::Index a, Eigen::Index b) {
    return es.eigenvalues()[a].real() > es.eigenvalues()[b].real();
  });
  // Eigenvalues within kNeutral of 0 are neutral modes (e.g. the whole body turning about a
  // free mount) at the difference quotients' resolution (rounding about 1e-16·|u̇|/1e-6 rad,
  // seen as |λ| up to about 1e-7 /s² on the fetus): an e-folding of 100 s or more.
  constexpr double kNeutral = 1e-4;
  int unstable = 0, neutral = 0;
  for (Eigen::Index i : order) {
    if (es.eigenvalues()[i].real() > kNeutral) ++unstable;
    else if (std::abs(es.eigenvalues()[i].real()) <= kNeutral) ++neutral;
  }
  std::printf("J = du_dot/dtheta at rest (%zu speeds, central differences of 1e-6 rad): %d eigenvalues with a "
              "positive real part, %d neutral (|Re| <= %g /s^2: e-folding 100 s or longer)\n",
              nu, unstable, neutral, kNeutral);
  std::printf("  %-22s %-14s %s\n", "eigenvalue (1/s^2)", "e-folding (ms)", "largest components of the mode (speed: share)");
  int shown = 0;
  for (Eigen::Index i : order) {
    const std::complex<double> lam = es.eigenvalues()[i];
    if (lam.real() <= kNeutral || shown >= 10) break;
    ++shown;
    const Eigen::VectorXcd v = es.eigenvectors().col(i);
    std::vector<std::pair<double, std::size_t>> comp;
    for (std::size_t k = 0; k < nu; ++k) comp.push_back({std::abs(v[static_cast<Eigen::Index>(k)]), k});
    std::sort(comp.rbegin(), comp.rend());
    const double norm = v.norm();
    std::string parts;
    for (std::size_t c = 0; c < std::min<std::size_t>(3, comp.size()); ++c) {
      char buf[96];
      std::snprintf(buf, sizeof buf, "%s%s %.2f", c ? ", " : "", names[comp[c].second].c_str(), comp[c].first / norm);
      parts += buf;
    }
    std::printf("  %12.7g%+10.4gi  %-14.3g %s\n", lam.real(), lam.imag(), 1e3 / std::real(std::sqrt(lam)), parts.c_str());
  }
  return 0;
} catch (const std::exception& ex) {
  std::fprintf(stderr, "posture_stability: %s\n", ex.what());
  return 1;
}
