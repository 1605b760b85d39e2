// Delay lines: cubic Hermite interpolation is exact for cubic polynomials, O(h^4) otherwise;
// history before the first sample is constant; pruning keeps every sample a read within the
// horizon needs; growth keeps the contents; save/load round-trips bit for bit.
#include <doctest/doctest.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <sstream>
#include <vector>

#include "dynamics/delay_bank.h"

using fetalsim::dynamics::DelayBank;

namespace {
double cubic(double t) { return 0.5 - 1.5 * t + 0.25 * t * t + 0.75 * t * t * t; }
double dcubic(double t) { return -1.5 + 0.5 * t + 2.25 * t * t; }
}  // namespace

TEST_CASE("Hermite reads reproduce a cubic exactly at any point between samples") {
  DelayBank bank(1, 10.0, 4);
  double t = 0.0;
  double v = cubic(t), s = dcubic(t);
  bank.reset(t, &v, &s);
  const double steps[] = {0.1, 0.37, 0.05, 0.6, 0.21, 0.9, 0.33};
  for (double h : steps) {
    t += h;
    v = cubic(t);
    s = dcubic(t);
    bank.push(t, &v, &s);
  }
  CHECK(bank.capacity() >= bank.samples());  // grew past its hint of 4
  for (double tr = 0.0; tr <= t; tr += 0.0173)
    CHECK(bank.read(0, tr) == doctest::Approx(cubic(tr)).epsilon(1e-13));
  // Before the first sample: the first value, held.
  CHECK(bank.read(0, -3.0) == cubic(0.0));
}

TEST_CASE("Hermite reads of a smooth signal converge at fourth order") {
  auto max_error = [](double h) {
    DelayBank bank(1, 100.0, 8);
    double v = std::sin(0.0), s = std::cos(0.0);
    bank.reset(0.0, &v, &s);
    for (int k = 1; k * h <= 2.0 + 1e-12; ++k) {
      const double t = k * h;
      v = std::sin(t);
      s = std::cos(t);
      bank.push(t, &v, &s);
    }
    double e = 0;
    for (double tr = 0; tr <= 2.0; tr += h / 7) e = std::max(e, std::abs(bank.read(0, tr) - std::sin(tr)));
    return e;
  };
  const double e1 = max_error(0.1), e2 = max_error(0.05);
  const double order = std::log2(e1 / e2);
  CHECK(order == doctest::Approx(4.0).epsilon(0.1));
  CHECK(e1 <= std::pow(0.1, 4) / 384 * 1.01);  // the bound h^4/384·max|f''''| with |sin''''| <= 1
}

TEST_CASE("pruning keeps what reads within the horizon need, and the bank round-trips") {
  DelayBank bank(2, 0.5, 4);
  double v[2] = {0, 0}, s[2] = {1, 2};
  bank.reset(0.0, v, s);
  for (int k = 1; k <= 1000; ++k) {
    const double t = 0.01 * k;
    v[0] = t;
    v[1] = 2 * t;
    bank.push(t, v, s);
  }
  CHECK(bank.firstTime() <= 10.0 - 0.5);
  CHECK(bank.samples() <= 53);
  CHECK(bank.read(0, 9.5) == doctest::Approx(9.5).epsilon(1e-12));
  CHECK(bank.read(1, 9.7234) == doctest::Approx(2 * 9.7234).epsilon(1e-12));
  std::stringstream ss;
  bank.save(ss);
  DelayBank copy(2, 0.5, 4);
  copy.load(ss);
  CHECK(copy.samples() == bank.samples());
  for (double tr = 9.5; tr <= 10.0; tr += 0.0031) CHECK(copy.read(1, tr) == bank.read(1, tr));
  // A push must move forward in time.
  CHECK_THROWS_AS(bank.push(5.0, v, s), std::logic_error);
}

TEST_CASE("a slope left NaN is estimated from the previous samples: exact for quadratics") {
  auto f = [](double t) { return 1.0 + 2.0 * t - 3.0 * t * t; };
  DelayBank bank(1, 10.0, 4);
  const double nan = std::nan("");
  double v = f(0.0), s = 2.0;  // the first sample's slope is given
  bank.reset(0.0, &v, &s);
  double t = 0.0;
  for (double h : {0.1, 0.25, 0.05, 0.3, 0.12}) {
    t += h;
    v = f(t);
    bank.push(t, &v, &nan);
  }
  // From the third sample on the quadratic through three samples is f itself, so its slope is
  // exact and the Hermite pieces between them reproduce f.
  for (double tr = 0.35; tr <= t; tr += 0.013) CHECK(bank.read(0, tr) == doctest::Approx(f(tr)).epsilon(1e-12));
}

TEST_CASE("a jump sample: reads before the jump see the old piece, at and after it the new one") {
  // Signal 0 is t until t = 1, then t + 10 (a jump of 10 at t = 1); signal 1 is continuous (2t).
  DelayBank bank(2, 5.0, 4);
  double v[2] = {0, 0}, s[2] = {1, 2};
  bank.reset(0.0, v, s);
  for (int k = 1; k <= 10; ++k) {
    const double t = 0.1 * k;
    v[0] = t;
    v[1] = 2 * t;
    bank.push(t, v, s);
  }
  const double t_jump = bank.lastTime();
  const double nan = std::nan("");
  double vj[2] = {t_jump + 10, 2 * t_jump}, sj[2] = {1, nan};
  bank.pushJump(t_jump, vj, sj);
  CHECK(bank.samples() == 12);
  for (int k = 1; k <= 5; ++k) {
    const double t = t_jump + 0.1 * k;
    v[0] = t + 10;
    v[1] = 2 * t;
    s[1] = nan;  // estimated: the secant after the jump, then the quadratic
    bank.push(t, v, s);
  }
  CHECK(bank.read(0, t_jump - 0.05) == doctest::Approx(t_jump - 0.05).epsilon(1e-13));
  CHECK(bank.read(0, t_jump - 1e-12) == doctest::Approx(t_jump).epsilon(1e-10));
  CHECK(bank.read(0, t_jump) == t_jump + 10);
  CHECK(bank.read(0, t_jump + 0.05) == doctest::Approx(t_jump + 10.05).epsilon(1e-13));
  // The continuous signal is unaffected (its NaN slope at the jump kept the old sample's, 2;
  // the secant after it is exact for a line).
  for (double tr = 0.5; tr <= t_jump + 0.5; tr += 0.0173) CHECK(bank.read(1, tr) == doctest::Approx(2 * tr).epsilon(1e-12));
  // A jump must be at the last sample's time.
  CHECK_THROWS_AS(bank.pushJump(t_jump, vj, sj), std::logic_error);
}

TEST_CASE("delay bank: every change of the history takes a version no bank has had") {
  DelayBank a(1, 0.05, 2), b(1, 0.05, 2);
  const double v = 1.0, s = 0.0;
  std::vector<std::uint64_t> seen;
  a.reset(0.0, &v, &s);
  seen.push_back(a.version());
  b.reset(0.0, &v, &s);
  seen.push_back(b.version());
  for (int k = 1; k <= 5; ++k) {  // the third push grows the ring (capacity 2)
    a.push(0.01 * k, &v, &s);
    seen.push_back(a.version());
  }
  a.pushJump(0.05, &v, &s);
  seen.push_back(a.version());
  std::stringstream io;
  a.save(io);
  const std::uint64_t before = b.version();
  b.load(io);
  seen.push_back(b.version());
  CHECK(b.version() != before);
  std::sort(seen.begin(), seen.end());
  CHECK(std::adjacent_find(seen.begin(), seen.end()) == seen.end());  // all different
  const std::uint64_t kept = a.version();
  (void)a.read(0, 0.02);  // reading changes nothing
  CHECK(a.version() == kept);
}
