#include "neuro/covariance_learning.h"

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <vector>

namespace fetalsim::neuro {

void normaliseRows(double* W, std::size_t rows, std::size_t cols) {
  for (std::size_t r = 0; r < rows; ++r) {
    double n = 0;
    for (std::size_t c = 0; c < cols; ++c) n += W[r * cols + c] * W[r * cols + c];
    n = std::sqrt(n);
    if (n > 0)
      for (std::size_t c = 0; c < cols; ++c) W[r * cols + c] /= n;
  }
}

CovarianceLearning::CovarianceLearning(const CovarianceLearningParams& p, std::size_t matrices, std::size_t rows,
                                       std::size_t cols)
    : p_(p), matrices_(matrices), rows_(rows), cols_(cols) {
  if (!(p_.interval > 0 && p_.window >= p_.interval))
    throw std::invalid_argument("covariance learning needs 0 < interval <= window");
  window_samples_ = static_cast<std::size_t>(std::llround(p_.window / p_.interval));
}

std::size_t CovarianceLearning::stateSize() const {
  const std::size_t M = sampleSize();
  return 2 + M + (p_.exponential_mean ? 0 : window_samples_ * M);
}

namespace {
// One row: w += a·dx, then w scaled to unit norm (a zero row stays). The update and the
// squared norm are one vectorised pass (the norm's partial sums in SIMD lanes, so its rounding
// differs from a sequential sum's), the scaling a second pass over the row while it is in the
// cache; it multiplies by 1/|w| (within an ulp of dividing by |w|).
void stepRow(double* __restrict w, const double* __restrict dx, double a, std::size_t K) {
  double s = 0;
#pragma omp simd reduction(+ : s)
  for (std::size_t k = 0; k < K; ++k) {
    const double v = w[k] + a * dx[k];
    w[k] = v;
    s += v * v;
  }
  if (!(s > 0)) return;
  const double inv = 1.0 / std::sqrt(s);
#pragma omp simd
  for (std::size_t k = 0; k < K; ++k) w[k] *= inv;
}
}  // namespace

void CovarianceLearning::update(const double* cur, double* W, double* st) const {
  const std::size_t n = rows_, K = cols_, M = sampleSize(), N = window_samples_;
  double* sums = st + 2;
  double* ring = st + 2 + M;
  const double count = st[0];
  const auto head = static_cast<std::size_t>(st[1]);
  // Hebbian covariance step against the means of the previous T seconds (none yet: no step).
  // The deviations x − x̄ are formed once per matrix (not once per row), into a per-thread
  // buffer that grows at the first update only.
  if (count > 0) {
    thread_local std::vector<double> dx_buffer;
    if (dx_buffer.size() < K) dx_buffer.resize(K);
    double* dx = dx_buffer.data();
    const double step = p_.eta * p_.interval;
    for (std::size_t m = 0; m < matrices_; ++m) {
      double* Wm = W + m * n * K;
      const double* yv = cur + m * (n + K);
      const double* xv = yv + n;
      const double* ym = sums + m * (n + K);
      const double* xm = ym + n;
      for (std::size_t k = 0; k < K; ++k) dx[k] = xv[k] - xm[k] / count;
      for (std::size_t j = 0; j < n; ++j) {
        const double dy = yv[j] - ym[j] / count;
        stepRow(Wm + j * K, dx, step * dy, K);
      }
    }
  }
  if (p_.exponential_mean) {
    const double k = count > 0 ? p_.interval / p_.window : 1.0;
    for (std::size_t i = 0; i < M; ++i) sums[i] += k * (cur[i] - sums[i]);
    st[0] = 1.0;
    return;
  }
  // Push the sample into the boxcar (dropping the oldest once the window is full).
  double* slot = ring + head * M;
  if (count >= static_cast<double>(N))
    for (std::size_t i = 0; i < M; ++i) sums[i] -= slot[i];
  for (std::size_t i = 0; i < M; ++i) {
    slot[i] = cur[i];
    sums[i] += cur[i];
  }
  st[0] = std::min(count + 1.0, static_cast<double>(N));
  st[1] = static_cast<double>((head + 1) % N);
}

}  // namespace fetalsim::neuro
