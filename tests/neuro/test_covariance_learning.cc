// Covariance learning (neuro/covariance_learning.cc) against a plain implementation of the same
// formula (MODEL.md §6: W += η·Δt·(y − ȳ)(x − x̄)ᵀ, rows to unit norm, boxcar or exponential
// means), on seeded random data over many updates: the weights agree to 1e-12 relative.

#include <doctest/doctest.h>

#include <algorithm>
#include <cmath>
#include <random>
#include <string>
#include <vector>

#include "neuro/covariance_learning.h"

namespace {
using fetalsim::neuro::CovarianceLearningParams;

// The formula as written, element by element, with its own state in plain containers.
struct PlainLearning {
  CovarianceLearningParams p;
  std::size_t mats, n, K, N;
  std::vector<std::vector<double>> ring;  // boxcar: the last N samples
  std::vector<double> mean;               // exponential: the running means
  bool started = false;
  PlainLearning(const CovarianceLearningParams& prm, std::size_t m, std::size_t rows, std::size_t cols)
      : p(prm), mats(m), n(rows), K(cols), N(static_cast<std::size_t>(std::llround(prm.window / prm.interval))) {}
  void update(const std::vector<double>& cur, std::vector<double>& W) {
    const std::size_t M = mats * (n + K);
    std::vector<double> avg(M, 0.0);
    bool have = false;
    if (p.exponential_mean) {
      have = started;
      avg = mean;
    } else if (!ring.empty()) {
      have = true;
      for (const auto& s : ring)
        for (std::size_t i = 0; i < M; ++i) avg[i] += s[i];
      for (double& a : avg) a /= static_cast<double>(ring.size());
    }
    if (have) {
      for (std::size_t m = 0; m < mats; ++m) {
        const std::size_t o = m * (n + K);
        for (std::size_t j = 0; j < n; ++j) {
          double* w = &W[(m * n + j) * K];
          for (std::size_t k = 0; k < K; ++k)
            w[k] += p.eta * p.interval * (cur[o + j] - avg[o + j]) * (cur[o + n + k] - avg[o + n + k]);
          double s = 0;
          for (std::size_t k = 0; k < K; ++k) s += w[k] * w[k];
          if (s > 0)
            for (std::size_t k = 0; k < K; ++k) w[k] /= std::sqrt(s);
        }
      }
    }
    if (p.exponential_mean) {
      if (!started) mean = cur;
      else
        for (std::size_t i = 0; i < M; ++i) mean[i] += p.interval / p.window * (cur[i] - mean[i]);
      started = true;
    } else {
      ring.push_back(cur);
      if (ring.size() > N) ring.erase(ring.begin());
    }
  }
};

double maxRelativeDifference(const std::vector<double>& a, const std::vector<double>& b) {
  double d = 0, scale = 0;
  for (std::size_t i = 0; i < a.size(); ++i) {
    d = std::max(d, std::abs(a[i] - b[i]));
    scale = std::max(scale, std::abs(b[i]));
  }
  return d / scale;
}
}  // namespace

TEST_CASE("covariance learning: the vectorised update equals the plain formula to 1e-12 (seeded random data)") {
  using fetalsim::neuro::CovarianceLearning;
  struct Case {
    std::size_t rows, cols;
    bool exponential;
    double window;
  };
  // Odd sizes (the SIMD loops' remainders), the one-joint size; boxcar windows that fill and
  // roll over within the run, and exponential means.
  for (const Case c : {Case{3, 7, false, 0.05}, Case{12, 109, false, 0.1}, Case{5, 33, true, 0.1}, Case{20, 257, false, 1.0}}) {
    const std::string what = std::to_string(c.rows) + " x " + std::to_string(c.cols) + (c.exponential ? ", exponential" : ", boxcar");
    INFO(what);
    CovarianceLearningParams p;
    p.eta = 0.5;  // large steps, so the weights move far in a few updates
    p.window = c.window;
    p.interval = 0.01;
    p.exponential_mean = c.exponential;
    CovarianceLearning L(p, 2, c.rows, c.cols);
    PlainLearning ref(p, 2, c.rows, c.cols);
    std::mt19937_64 rng(12345 + c.cols);
    std::uniform_real_distribution<double> u(-1.0, 1.0), pos(0.0, 1.0);
    std::vector<double> W(2 * c.rows * c.cols), st(L.stateSize(), 0.0);
    for (double& w : W) w = u(rng);
    const std::vector<double> W0 = W;
    std::vector<double> Wref = W;
    std::vector<double> cur(L.sampleSize());
    for (int step = 0; step < 60; ++step) {
      for (double& x : cur) x = pos(rng);
      L.update(cur.data(), W.data(), st.data());
      ref.update(cur, Wref);
    }
    CHECK(maxRelativeDifference(W, Wref) < 1e-12);
    CHECK(maxRelativeDifference(W, W0) > 0.1);  // the weights moved far from the start
    // Rows at unit norm.
    for (std::size_t r = 0; r < 2 * c.rows; ++r) {
      double s = 0;
      for (std::size_t k = 0; k < c.cols; ++k) s += W[r * c.cols + k] * W[r * c.cols + k];
      CHECK(std::sqrt(s) == doctest::Approx(1.0).epsilon(1e-14));
    }
  }
}
