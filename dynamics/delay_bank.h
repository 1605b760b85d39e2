#pragma once
// Delay lines: the history of a bank of scalar signals that share one time axis, recorded
// after every accepted integrator step (time, value, slope) and read at any past time by
// piecewise cubic Hermite interpolation. The interpolant is exact for cubic polynomials and its
// error on a smooth signal is at most h^4/384 * max|f''''| for a step h.
//
// Before the first sample (t < t0) a signal's history is its first value, held constant
// (the usual constant initial history of a delay equation). The first sample's slope is the
// right-sided derivative at t0, so the interpolant on the first step is the solution's.
//
// The ring grows (outside the RHS, in push()) when a step recorded would drop a sample still
// within the longest delay; reads never allocate.

#include <cstddef>
#include <cstdint>
#include <iosfwd>
#include <vector>

namespace fetalsim::dynamics {

/// Where a time falls in the history: samples k0 and k1 (ring positions) and the cubic
/// Hermite weights on value0, slope0, value1, slope1 (slopes already multiplied by h).
struct HermiteWeights {
  std::size_t k0 = 0, k1 = 0;
  double w_v0 = 1, w_s0 = 0, w_v1 = 0, w_s1 = 0;
};

class DelayBank {
 public:
  DelayBank() = default;
  /// `signals` columns; history kept for `horizon` seconds (the longest delay read);
  /// `capacity_hint` samples are allocated up front.
  DelayBank(std::size_t signals, double horizon, std::size_t capacity_hint);

  std::size_t signals() const { return n_; }
  double horizon() const { return horizon_; }
  std::size_t samples() const { return count_; }
  /// Changes whenever the history does (reset, push, pushJump, load, and the ring's growth), to
  /// a value no bank of the process has had: reads at one time with one version give the same
  /// values.
  std::uint64_t version() const { return version_; }
  std::size_t capacity() const { return times_.size(); }
  double firstTime() const;
  double lastTime() const;

  /// Forget everything and record the first sample.
  void reset(double t0, const double* values, const double* slopes);
  /// Record a sample at t > lastTime(); drops samples older than t - horizon that are no
  /// longer needed for interpolation. A NaN slope is estimated from the previous two samples
  /// (the derivative of the interpolating quadratic: second-order accurate).
  void push(double t, const double* values, const double* slopes);
  /// Record a second sample at lastTime() itself: a jump of some signals at that time (after a
  /// discrete update). A read at exactly that time, or later, sees the new sample; a read
  /// before it the interval that ends with the old one. A NaN slope keeps the old sample's.
  void pushJump(double t, const double* values, const double* slopes);

  /// Weights for reading every signal at time t. Requires t <= lastTime(). No allocation.
  HermiteWeights locate(double t) const;
  /// Signal i at the located time.
  double value(std::size_t i, const HermiteWeights& w) const {
    return w.w_v0 * values_[w.k0 * n_ + i] + w.w_s0 * slopes_[w.k0 * n_ + i] +
           w.w_v1 * values_[w.k1 * n_ + i] + w.w_s1 * slopes_[w.k1 * n_ + i];
  }
  double read(std::size_t i, double t) const { return value(i, locate(t)); }

  /// Binary round trip of the whole history (part of a checkpoint).
  void save(std::ostream& os) const;
  void load(std::istream& is);

 private:
  std::size_t ring(std::size_t logical) const { return (head_ + logical) % times_.size(); }
  void grow();
  double estimateSlope(std::size_t i, double t, double v) const;

  std::size_t n_ = 0;
  double horizon_ = 0;
  std::vector<double> times_;   // ring of sample times
  std::vector<double> values_;  // ring of samples, n_ values each
  std::vector<double> slopes_;
  std::size_t head_ = 0;   // ring position of the oldest sample
  std::size_t count_ = 0;  // samples held
  std::uint64_t version_ = 0;
};

}  // namespace fetalsim::dynamics
