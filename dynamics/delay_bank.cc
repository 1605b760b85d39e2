#include "dynamics/delay_bank.h"

#include <algorithm>
#include <atomic>
#include <cmath>
#include <istream>
#include <ostream>
#include <stdexcept>
#include <string>

#include "dynamics/binary_io.h"

namespace fetalsim::dynamics {

namespace {
// Versions unique over every bank of the process: a history, once changed, never again
// carries a version a reader may have kept (a bank assigned anew included).
std::uint64_t nextVersion() {
  static std::atomic<std::uint64_t> counter{0};
  return ++counter;
}
}  // namespace

DelayBank::DelayBank(std::size_t signals, double horizon, std::size_t capacity_hint)
    : n_(signals), horizon_(horizon) {
  const std::size_t cap = std::max<std::size_t>(capacity_hint, 4);
  times_.assign(cap, 0.0);
  values_.assign(cap * n_, 0.0);
  slopes_.assign(cap * n_, 0.0);
}

double DelayBank::firstTime() const { return times_[ring(0)]; }
double DelayBank::lastTime() const { return times_[ring(count_ - 1)]; }

void DelayBank::reset(double t0, const double* values, const double* slopes) {
  version_ = nextVersion();
  head_ = 0;
  count_ = 1;
  times_[0] = t0;
  std::copy(values, values + n_, values_.begin());
  for (std::size_t i = 0; i < n_; ++i) slopes_[i] = std::isnan(slopes[i]) ? 0.0 : slopes[i];
}

// A slope the producer could not give (NaN): the derivative at t of the quadratic through the
// last two samples and (t, v), or the secant with one sample (second- or first-order accurate).
double DelayBank::estimateSlope(std::size_t i, double t, double v) const {
  const std::size_t k1 = ring(count_ - 1);
  const double t1 = times_[k1], v1 = values_[k1 * n_ + i];
  if (count_ < 2) return (v - v1) / (t - t1);
  const std::size_t k0 = ring(count_ - 2);
  const double t0 = times_[k0], v0 = values_[k0 * n_ + i];
  if (t0 == t1) return (v - v1) / (t - t1);  // a jump at t1 (pushJump): the secant after it
  return v0 * (t - t1) / ((t0 - t1) * (t0 - t)) + v1 * (t - t0) / ((t1 - t0) * (t1 - t)) +
         v * (2 * t - t0 - t1) / ((t - t0) * (t - t1));
}

void DelayBank::grow() {
  version_ = nextVersion();
  const std::size_t old_cap = times_.size();
  const std::size_t cap = old_cap * 2;
  std::vector<double> t(cap), v(cap * n_), s(cap * n_);
  for (std::size_t j = 0; j < count_; ++j) {
    const std::size_t k = ring(j);
    t[j] = times_[k];
    std::copy_n(values_.begin() + k * n_, n_, v.begin() + j * n_);
    std::copy_n(slopes_.begin() + k * n_, n_, s.begin() + j * n_);
  }
  times_.swap(t);
  values_.swap(v);
  slopes_.swap(s);
  head_ = 0;
}

void DelayBank::push(double t, const double* values, const double* slopes) {
  version_ = nextVersion();
  if (count_ == 0) {
    reset(t, values, slopes);
    return;
  }
  if (!(t > lastTime()))
    throw std::logic_error("DelayBank::push: time " + std::to_string(t) +
                           " not after the last sample " + std::to_string(lastTime()));
  // Drop the oldest sample while the next one is still at or before t - horizon: a read at
  // t' >= t - horizon then always has a bracketing pair.
  const double keep_from = t - horizon_;
  while (count_ >= 2 && times_[ring(1)] <= keep_from) {
    head_ = (head_ + 1) % times_.size();
    --count_;
  }
  if (count_ == times_.size()) grow();
  const std::size_t k = ring(count_);
  for (std::size_t i = 0; i < n_; ++i)
    slopes_[k * n_ + i] = std::isnan(slopes[i]) ? estimateSlope(i, t, values[i]) : slopes[i];
  times_[k] = t;
  std::copy(values, values + n_, values_.begin() + k * n_);
  ++count_;
}

void DelayBank::pushJump(double t, const double* values, const double* slopes) {
  version_ = nextVersion();
  if (count_ == 0 || t != lastTime())
    throw std::logic_error("DelayBank::pushJump: time " + std::to_string(t) + " is not the last sample's");
  if (count_ == times_.size()) grow();
  const std::size_t k_prev = ring(count_ - 1);
  const std::size_t k = ring(count_);
  for (std::size_t i = 0; i < n_; ++i)
    slopes_[k * n_ + i] = std::isnan(slopes[i]) ? slopes_[k_prev * n_ + i] : slopes[i];
  times_[k] = t;
  std::copy(values, values + n_, values_.begin() + k * n_);
  ++count_;
}

HermiteWeights DelayBank::locate(double t) const {
  HermiteWeights w;
  const double t_first = times_[ring(0)];
  if (count_ == 1 || t <= t_first) {
    // Constant history before the first sample (and at it).
    w.k0 = w.k1 = ring(0);
    return w;
  }
  // Binary search for the last sample at or before t (logical index lo).
  std::size_t lo = 0, hi = count_ - 1;
  if (t >= times_[ring(hi)]) {
    w.k0 = w.k1 = ring(hi);
    return w;
  }
  while (hi - lo > 1) {
    const std::size_t mid = (lo + hi) / 2;
    if (times_[ring(mid)] <= t)
      lo = mid;
    else
      hi = mid;
  }
  w.k0 = ring(lo);
  w.k1 = ring(hi);
  const double t0 = times_[w.k0];
  const double h = times_[w.k1] - t0;
  const double s = (t - t0) / h;
  const double s2 = s * s, s3 = s2 * s;
  w.w_v0 = 2 * s3 - 3 * s2 + 1;
  w.w_s0 = (s3 - 2 * s2 + s) * h;
  w.w_v1 = -2 * s3 + 3 * s2;
  w.w_s1 = (s3 - s2) * h;
  return w;
}

void DelayBank::save(std::ostream& os) const {
  io::write(os, static_cast<std::uint64_t>(n_));
  io::write(os, horizon_);
  io::write(os, static_cast<std::uint64_t>(count_));
  for (std::size_t j = 0; j < count_; ++j) {
    const std::size_t k = ring(j);
    io::write(os, times_[k]);
    io::writeArray(os, values_.data() + k * n_, n_);
    io::writeArray(os, slopes_.data() + k * n_, n_);
  }
}

void DelayBank::load(std::istream& is) {
  version_ = nextVersion();
  const auto n = io::read<std::uint64_t>(is);
  if (n != n_) throw std::runtime_error("delay bank: checkpoint has " + std::to_string(n) +
                                        " signals, the model " + std::to_string(n_));
  horizon_ = io::read<double>(is);
  const auto count = io::read<std::uint64_t>(is);
  std::size_t cap = std::max<std::size_t>(times_.size(), 4);
  while (cap < count) cap *= 2;
  times_.assign(cap, 0.0);
  values_.assign(cap * n_, 0.0);
  slopes_.assign(cap * n_, 0.0);
  head_ = 0;
  count_ = count;
  for (std::size_t j = 0; j < count_; ++j) {
    times_[j] = io::read<double>(is);
    io::readArray(is, values_.data() + j * n_, n_);
    io::readArray(is, slopes_.data() + j * n_, n_);
  }
}

}  // namespace fetalsim::dynamics
