#pragma once
// Covariance learning of the tactile weights (MODEL.md §6, M10 eq. 2-4), between steps every
// `interval` seconds, for a set of equally sized rows × cols matrices W_m:
//   W_m += η·Δt·(y_m − ȳ_m)(x_m − x̄_m)ᵀ,  then each row of W_m scaled to unit norm,
// with ȳ, x̄ the means over the previous T seconds of the samples taken at each update: a
// boxcar (M10) or an exponential running mean with time constant T, m ← m + (Δt/T)·(x − m),
// started at the first sample. No step until one sample is in the means.
//
// The learning state (a plain array, saved with the run) is [count, head, sums (M), ring
// (N × M)] with M the values per sample and N = T/Δt samples (no ring for exponential means,
// where `sums` holds the means themselves and count is 1 once started).

#include <cstddef>

namespace fetalsim::neuro {

struct CovarianceLearningParams {
  double eta = 0.001;      ///< η, per second of simulated time
  double window = 10.0;    ///< T, s
  double interval = 0.01;  ///< Δt, s between updates
  bool exponential_mean = false;
};

/// Scale each row of the rows × cols row-major W to unit Euclidean norm (zero rows stay).
void normaliseRows(double* W, std::size_t rows, std::size_t cols);

class CovarianceLearning {
 public:
  /// `matrices` matrices of rows × cols. Throws std::invalid_argument unless
  /// 0 < interval <= window.
  CovarianceLearning(const CovarianceLearningParams& p, std::size_t matrices, std::size_t rows, std::size_t cols);

  /// N: samples in the boxcar window, round(T/Δt).
  std::size_t windowSamples() const { return window_samples_; }
  /// M: values per sample, matrices·(rows + cols), laid out per matrix as [y (rows), x (cols)].
  std::size_t sampleSize() const { return matrices_ * (rows_ + cols_); }
  /// Doubles of learning state.
  std::size_t stateSize() const;

  /// One update with the current sample (sampleSize() values): the covariance step of every
  /// matrix in W (matrix after matrix, each row-major), its rows renormalised, then the sample
  /// joins the means in `state`.
  void update(const double* sample, double* W, double* state) const;

 private:
  CovarianceLearningParams p_;
  std::size_t matrices_, rows_, cols_, window_samples_;
};

}  // namespace fetalsim::neuro
