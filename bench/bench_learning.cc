// Learning benchmark (prints figures; not a test): the cost of one covariance-learning update
// (neuro::CovarianceLearning::update: two rows × cols matrices, their covariance step and row
// normalisation, then the sample into the 10 s boxcar) for the one-joint model's sizes (12
// units × 109 tactile points, uniform and uneven layouts) and the fetal model's (198 × 1542,
// the TPD layout; 198 × 448, uniform), against the plain form of the same formula (a division
// by the sample count per element, sequential row norms, a division per element), the form the
// update had before it was vectorised. Seeded random weights and samples.
//
// Times are the thread's CPU time (a loaded machine's preemptions do not count).
//
// usage: bench_learning [updates]   (default 400)
#include <time.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <random>
#include <string>
#include <vector>

#include "neuro/covariance_learning.h"

using namespace fetalsim;
namespace {
double cpuSeconds() {
  timespec ts;
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
  return static_cast<double>(ts.tv_sec) + 1e-9 * static_cast<double>(ts.tv_nsec);
}

// The plain covariance step of one matrix (before: per element xm/count, then the rows' norms
// and divisions).
void plainStep(double step, double count, std::size_t n, std::size_t K, const double* yv, const double* xv,
               const double* ym, const double* xm, double* W) {
  for (std::size_t j = 0; j < n; ++j) {
    const double dy = yv[j] - ym[j] / count;
    for (std::size_t k = 0; k < K; ++k) W[j * K + k] += step * dy * (xv[k] - xm[k] / count);
  }
  neuro::normaliseRows(W, n, K);
}

struct Size {
  const char* name;
  std::size_t rows, cols;
};
}  // namespace

int main(int argc, char** argv) {
  const int updates = argc > 1 ? std::max(1, std::atoi(argv[1])) : 400;
  const Size sizes[] = {{"one-joint, 12 x 109", 12, 109}, {"fetus uniform, 198 x 448", 198, 448},
                        {"fetus TPD, 198 x 1542", 198, 1542}};
  neuro::CovarianceLearningParams p;  // η 0.001, T 10 s, Δt 10 ms: the models' defaults
  std::printf("covariance learning: two matrices per update, %d updates per size\n", updates);
  for (const Size& sz : sizes) {
    neuro::CovarianceLearning L(p, 2, sz.rows, sz.cols);
    std::mt19937_64 rng(7);
    std::uniform_real_distribution<double> u(-1.0, 1.0), pos(0.0, 1.0);
    const std::size_t M = L.sampleSize(), nK = sz.rows * sz.cols;
    std::vector<double> W(2 * nK), st(L.stateSize(), 0.0);
    for (double& w : W) w = u(rng);
    neuro::normaliseRows(W.data(), sz.rows, sz.cols);
    neuro::normaliseRows(W.data() + nK, sz.rows, sz.cols);
    // Samples cycled through (the window fills as in a run).
    const int distinct = 64;
    std::vector<double> samples(distinct * M);
    for (double& s : samples) s = pos(rng);
    for (int i = 0; i < 8; ++i) L.update(&samples[(i % distinct) * M], W.data(), st.data());  // means started
    // The library's update (whole: the steps of both matrices and the boxcar).
    double t0 = cpuSeconds();
    for (int i = 0; i < updates; ++i) L.update(&samples[(i % distinct) * M], W.data(), st.data());
    const double lib_us = 1e6 * (cpuSeconds() - t0) / updates;
    // The plain form of the two matrices' steps alone, at the same means.
    const double count = st[0];
    const double* sums = st.data() + 2;
    t0 = cpuSeconds();
    for (int i = 0; i < updates; ++i) {
      const double* cur = &samples[(i % distinct) * M];
      for (std::size_t m = 0; m < 2; ++m) {
        const double* yv = cur + m * (sz.rows + sz.cols);
        const double* ym = sums + m * (sz.rows + sz.cols);
        plainStep(p.eta * p.interval, count, sz.rows, sz.cols, yv, yv + sz.rows, ym, ym + sz.rows, W.data() + m * nK);
      }
    }
    const double plain_us = 1e6 * (cpuSeconds() - t0) / updates;
    std::printf("  %-26s update %8.2f us (the plain form's two steps alone: %8.2f us), %.2f ms per simulated s at 100 Hz\n",
                sz.name, lib_us, plain_us, 0.1 * lib_us);
  }
  return 0;
}
