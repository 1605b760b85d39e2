// Muscle, spindle and tendon-organ kernels at the reference points of MODEL.md §4.
#include <doctest/doctest.h>

#include <array>
#include <cmath>
#include <complex>

#include "muscles/muscle.h"
#include "muscles/spindle.h"
#include "muscles/tendon_organ.h"

using namespace fetalsim::muscles;

TEST_CASE("force-length and force-velocity at their reference points") {
  CHECK(forceLength(1.0) == 1.0);
  CHECK(forceLength(0.6) < forceLength(0.9));
  CHECK(forceLength(1.4) < forceLength(1.1));
  CHECK(forceVelocity(0.0) == 1.0);
  CHECK(forceVelocity(1e9) == doctest::Approx(7.3125 / 4.0625).epsilon(1e-6));  // lengthening asymptote 1.8
  CHECK(forceVelocity(-1.0) == 0.0);
  CHECK(forceVelocity(-2.0) == 0.0);
  // C¹ at v = 0: both branches have slope 3.25.
  const double h = 1e-7;
  CHECK((forceVelocity(h) - 1.0) / h == doctest::Approx(3.25).epsilon(1e-5));
  CHECK((1.0 - forceVelocity(-h)) / h == doctest::Approx(3.25).epsilon(1e-5));
}

TEST_CASE("passive force and damping are continuous at their breakpoints") {
  // x = 0.05·l: breakpoints at x = 0.036 (l = 0.72) and x = 0.057 (l = 1.14).
  const double e = 1e-12;
  CHECK(passiveForce(0.72 - e) == 0.0);
  CHECK(passiveForce(0.72 + e) < 1e-10);  // 0.1663·208.2·0.05·e: continuous from 0
  CHECK(passiveForce(1.14 - e) == doctest::Approx(passiveForce(1.14 + e)).epsilon(2e-4));  // 13.005 vs 13.0076
  CHECK(passiveForce(1.14 + e) == doctest::Approx(13.0076).epsilon(1e-9));
  CHECK(passiveDamping(1.14 - e) == doctest::Approx(27.4).epsilon(1e-3));
  CHECK(passiveDamping(1.14 + e) == 27.4);
  // At the natural length the passive part is not zero: fp(1) ≈ 2.901.
  CHECK(passiveForce(1.0) == doctest::Approx(0.1663 * (std::exp(208.2 * 0.014) - 1.0)).epsilon(1e-15));
  CHECK(passiveForce(1.0) == doctest::Approx(2.901).epsilon(1e-3));
}

TEST_CASE("muscle force at l = 1, v = 0 is Fmax·(a + fp(1)/100)") {
  MuscleParams p;
  p.f_max = 100;
  for (double a : {0.0, 0.3, 1.0}) {
    const double expect = p.f_max * (a + passiveForce(1.0) / 100.0);
    CHECK(muscleForce(p, a, 1.0, 0.0) == doctest::Approx(expect).epsilon(1e-12));
  }
  CHECK(muscleForce(p, 0.0, 0.5, -0.5) == 0.0);  // never pushes
}

TEST_CASE("activation dynamics: steady states and rates") {
  CHECK(activationRateDot(150, 150) == 0.0);
  CHECK(activationDrive(30.0) == doctest::Approx(0.5));
  CHECK(activationDot(0.5, 0.5) == 0.0);
  CHECK(activationDot(1.0, 0.0) == doctest::Approx(22.0));
}

namespace {
// Steady-state Ia by integrating the spindle (intrafusal length and Ia filter) at fixed x.
double steadyIa(double l, double fusimotor) {
  SpindleParams p;
  const double x = 0.05 * l;
  double y = x - 0.5 * spindleRestingZ(x, fusimotor);  // start away from rest
  double f[3] = {0, 0, 0};
  const double dt = 2e-6;
  for (int k = 0; k < 1500000; ++k) {  // 3 s, explicit Euler (stable: fastest rate ~ 1e4/s)
    double fd[3];
    const double dy = intrafusalVelocity(p, x, y, fusimotor);
    iaFilterDot(p, x - y, f, fd);
    y += dt * dy;
    for (int i = 0; i < 3; ++i) f[i] += dt * fd[i];
  }
  return iaRate(p, f);
}
}  // namespace

TEST_CASE("resting spindle: z = 0.015/(b + 1), Ia ≈ 48 pulses/s, with i = 150: Ia ≈ 560") {
  CHECK(spindleRestingZ(0.05, 0.0) == doctest::Approx(0.015 / 100.0).epsilon(1e-9));
  const double b150 = spindleB(150);
  CHECK(spindleRestingZ(0.05, 150.0) == doctest::Approx(0.015 / (b150 + 1.0)).epsilon(1e-9));
  CHECK(steadyIa(1.0, 0.0) == doctest::Approx(48.0).epsilon(1e-3));
  CHECK(steadyIa(1.0, 150.0) == doctest::Approx(320e3 * 0.015 / (b150 + 1.0)).epsilon(1e-3));  // 557
  CHECK(spindleFls(0.0025 - 1e-12) == doctest::Approx(spindleFls(0.0025)).epsilon(1e-6));
}

namespace {
std::complex<double> leadLagH(const LeadLag& s, std::complex<double> jw) { return (1.0 + jw / s.zero) / (1.0 + jw / s.pole); }
// Frequency response of a state-space section chain, by integrating a sinusoid and fitting the
// output's amplitude over the last periods.
}  // namespace

TEST_CASE("Ia and Ib filters: DC gain 1, and the tendon organ's high-frequency gain") {
  SpindleParams sp;
  double f[3] = {0.3, -0.2, 0.1}, fd[3];
  // Steady state for a constant input is x = input in every section.
  const double z = 1.7e-3;
  double xs[3] = {z, z, z};
  iaFilterDot(sp, z, xs, fd);
  CHECK(std::abs(fd[0]) + std::abs(fd[1]) + std::abs(fd[2]) < 1e-12);
  CHECK(iaRate(sp, xs) == doctest::Approx(320e3 * z));
  (void)f;
  TendonOrganParams tp;
  double x[3] = {0.4, 0.4, 0.4}, xd[3];
  CHECK(tendonOrganDot(tp, 0.4, x, xd) == doctest::Approx(0.4).epsilon(1e-15));
  CHECK(std::abs(xd[0]) + std::abs(xd[1]) + std::abs(xd[2]) < 1e-15);
  // Instantaneous response to a step from rest: the direct term Π p/z ≈ 4.11.
  double rest[3] = {0, 0, 0};
  CHECK(tendonOrganDot(tp, 1.0, rest, xd) == doctest::Approx((0.2 / 0.15) * (2.0 / 1.5) * (37.0 / 16.0)).epsilon(1e-14));
  // The cascade equals the transfer function at an arbitrary frequency: each section's state
  // space (A = -p, B = p, C = 1 - p/z, D = p/z) gives C/(jω + p)·p + D = H(jω).
  const std::complex<double> jw(0.0, 3.7);
  for (const LeadLag& s : {tp.s1, tp.s2, tp.s3, sp.s1, sp.s2}) {
    const std::complex<double> ss = (1.0 - s.pole / s.zero) * s.pole / (jw + s.pole) + s.pole / s.zero;
    CHECK(std::abs(ss - leadLagH(s, jw)) < 1e-14);
  }
  tp.units = TendonOrganUnits::NanoAmpere;
  CHECK(tendonOrganNormalised(tp, 50.0) == 0.5);
  tp.units = TendonOrganUnits::Normalised;
  CHECK(tendonOrganNormalised(tp, 0.5) == 0.5);
}

namespace {
// The spindle over [0, T] by spindleStep() in n equal steps, for x(t) = x0 + A·sin(ωt) and a
// constant fusimotor drive; returns {y, x1, x2, x3} at T.
std::array<double, 4> sdirk(double x0, double A, double w, double fusimotor, double T, int n) {
  SpindleParams p;
  const double zr = spindleRestingZ(x0, fusimotor);
  std::array<double, 4> s{x0 - zr, zr, zr, zr}, next{};
  const double h = T / n;
  for (int k = 0; k < n; ++k) {
    const double t = k * h, ta = t + kSpindleSdirkGamma * h, tb = t + h;
    spindleStep(p, s.data(), h, x0 + A * std::sin(w * ta), fusimotor, x0 + A * std::sin(w * tb), fusimotor, next.data());
    s = next;
  }
  return s;
}
}  // namespace

TEST_CASE("spindle step (SDIRK2): the resting state held, order 2, stable where the law is stiff") {
  SpindleParams p;
  // The resting state is a fixed point of a step of any length.
  for (double l : {1.0, 0.72, 0.55}) {
    const double x = 0.05 * l, zr = spindleRestingZ(x, 20.0);
    const double s0[4] = {x - zr, zr, zr, zr};
    double s1[4];
    const double err = spindleStep(p, s0, 5e-3, x, 20.0, x, 20.0, s1);
    INFO(l);
    for (int k = 0; k < 4; ++k) CHECK(s1[k] == doctest::Approx(s0[k]).epsilon(1e-12));
    CHECK(err < 1e-13);
  }
  // Stiffness: at l = 0.55 (ls < 0, fls small) ∂(dy/dt)/∂y is about −3e4 /s.
  // (At rest fvs = 1, where the law's two branches meet: the slope is taken on either side.)
  const double x = 0.05 * 0.55, zr = spindleRestingZ(x, 0.0);
  for (double side : {0.9, 1.1}) {
    double dfdy = 0;
    const double y = x - side * zr, h = 1e-12;
    intrafusalVelocity(p, x, y, 0.0, &dfdy);
    CHECK(dfdy < -1e4);
    CHECK((intrafusalVelocity(p, x, y + h, 0.0) - intrafusalVelocity(p, x, y - h, 0.0)) / (2 * h) ==
          doctest::Approx(dfdy).epsilon(1e-4));
  }
  // Order 2 on a stretch at 2 Hz (l 0.9 ± 0.05) over 0.2 s: halving h divides the error by 4.
  const auto ref = sdirk(0.045, 0.0025, 4 * M_PI, 30.0, 0.2, 25600);
  double e[3];
  for (int i = 0; i < 3; ++i) {
    const auto s = sdirk(0.045, 0.0025, 4 * M_PI, 30.0, 0.2, 50 << i);
    e[i] = 0;
    for (int k = 0; k < 4; ++k) e[i] = std::max(e[i], std::abs(s[k] - ref[k]));
  }
  CHECK(e[0] / e[1] == doctest::Approx(4.0).epsilon(0.2));
  CHECK(e[1] / e[2] == doctest::Approx(4.0).epsilon(0.2));
  // Stable at short lengths with a step 300 times the stiff time constant: a stretch from
  // l = 0.55 stays bounded and ends near the fine solution.
  const auto fine = sdirk(0.0275, 0.001, 4 * M_PI, 0.0, 0.1, 20000), coarse = sdirk(0.0275, 0.001, 4 * M_PI, 0.0, 0.1, 10);
  for (int k = 0; k < 4; ++k) CHECK(std::abs(coarse[k] - fine[k]) < 2e-5);
}
