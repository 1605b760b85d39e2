#include "dynamics/spinal_circuit_block.h"

#include <cmath>
#include <limits>
#include <stdexcept>

#include "neuro/spinal_neuron.h"

namespace fetalsim::dynamics {

namespace {
enum : std::size_t { kAlpha = 0, kGamma = 2, kS0 = 4, kV = 6, kU = 7 };
// Scratch per unit: the clipped inputs of α, γ, S0, the NO's tactile and muscle inputs, y_α.
enum : std::size_t { sInAlpha = 0, sInGamma = 1, sInS0 = 2, sTactile = 3, sMuscle = 4, sYAlpha = 5 };
constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

// Read layout: per unit Ia, Ib, y_S0 (D_LR), y_NO (D_LR); then per tactile point x (D_α), IN (D_NO).
enum : std::size_t { rIa = 0, rIb = 1, rS0 = 2, rNO = 3, kReadsPerUnit = 4 };

void normaliseRows(double* W, std::size_t rows, std::size_t cols) {
  for (std::size_t r = 0; r < rows; ++r) {
    double n = 0;
    for (std::size_t c = 0; c < cols; ++c) n += W[r * cols + c] * W[r * cols + c];
    n = std::sqrt(n);
    if (n > 0)
      for (std::size_t c = 0; c < cols; ++c) W[r * cols + c] /= n;
  }
}
}  // namespace

SpinalCircuitBlock::SpinalCircuitBlock(SpinalCircuitParams p) : p_(std::move(p)) {
  if (p_.units == 0) throw std::invalid_argument("circuit: no units");
  if (p_.learn && !(p_.interval > 0 && p_.window >= p_.interval))
    throw std::invalid_argument("circuit: learning needs 0 < interval <= window");
}

std::size_t SpinalCircuitBlock::windowSamples() const {
  return static_cast<std::size_t>(std::llround(p_.window / p_.interval));
}

std::vector<std::string> SpinalCircuitBlock::stateNames() const {
  static const char* s[] = {"alpha_w1", "alpha_w2", "gamma_w1", "gamma_w2", "s0_w1", "s0_w2", "no_v", "no_u"};
  std::vector<std::string> n;
  for (std::size_t j = 0; j < p_.units; ++j)
    for (const char* k : s) n.push_back("unit" + std::to_string(j) + "." + k);
  return n;
}

void SpinalCircuitBlock::initialState(std::mt19937_64& rng, double* y0) const {
  // Neurons at rest; oscillators v ~ U[−0.1, 0], u = 0 (MODEL.md §5.2 CHOICE).
  std::uniform_real_distribution<double> v0(-0.1, 0.0);
  for (std::size_t j = 0; j < p_.units; ++j) {
    double* y = y0 + kStates * j;
    for (std::size_t k = 0; k < 6; ++k) y[k] = 0.0;
    y[kV] = v0(rng);
    y[kU] = 0.0;
  }
}

std::vector<std::string> SpinalCircuitBlock::signalNames() const {
  std::vector<std::string> n;
  for (const char* kind : {"alpha", "gamma", "s0", "no"})
    for (std::size_t j = 0; j < p_.units; ++j) n.push_back(kind + std::to_string(j));
  return n;
}

std::vector<DelayedRead> SpinalCircuitBlock::delayedReads() const {
  std::vector<DelayedRead> r;
  for (std::size_t j = 0; j < p_.units; ++j) {
    const std::string i = std::to_string(j);
    r.push_back({p_.ia_signal + i, p_.afferent_delay});
    r.push_back({p_.ib_signal + i, p_.afferent_delay});
    r.push_back({p_.name + ".s0" + i, p_.d_lr});
    r.push_back({p_.name + ".no" + i, p_.d_lr});
  }
  for (std::size_t k = 0; k < p_.tactile; ++k) r.push_back({p_.merkel_signal + std::to_string(k), p_.d_alpha});
  for (std::size_t k = 0; k < p_.tactile; ++k) r.push_back({p_.in_signal + std::to_string(k), p_.d_no});
  return r;
}

// Stage 6b: every neuron's input and output (the outputs are the block's signals; the inputs
// go to the scratch for the derivatives).
void SpinalCircuitBlock::signals(const EvalContext& ctx, const double* y, const double* ydot, double* values,
                                 double* slopes) const {
  const std::size_t n = p_.units, K = p_.tactile;
  const double* x_merkel = ctx.delayed + kReadsPerUnit * n;
  const double* x_in = x_merkel + K;
  const double* W_alpha = ctx.params;
  const double* W_no = ctx.params ? ctx.params + n * K : nullptr;
  for (std::size_t j = 0; j < n; ++j) {
    const double* yj = y + kStates * j;
    const double* rd = ctx.delayed + kReadsPerUnit * j;
    double* s = ctx.scratch + 6 * j;
    double tact_alpha = 0, tact_no = 0;
    if (W_alpha)
      for (std::size_t k = 0; k < K; ++k) {
        tact_alpha += W_alpha[j * K + k] * x_merkel[k];
        tact_no += W_no[j * K + k] * x_in[k];
      }
    s[sInAlpha] = neuro::clip01(rd[rNO] + p_.ia_to_alpha * rd[rIa] + p_.ib_to_alpha * rd[rIb] + p_.g_alpha * tact_alpha);
    const double y_alpha = neuro::spinalNeuronOutput(s[sInAlpha], yj + kAlpha);
    s[sYAlpha] = y_alpha;
    s[sInGamma] = neuro::clip01(p_.alpha_to_gamma * y_alpha);
    s[sInS0] = neuro::clip01(p_.ia_to_s0 * rd[rIa]);
    s[sTactile] = tact_no;
    s[sMuscle] = p_.s0_to_no * rd[rS0] + p_.muscle_offset;
    values[j] = y_alpha;
    values[n + j] = neuro::spinalNeuronOutput(s[sInGamma], yj + kGamma);
    values[2 * n + j] = neuro::spinalNeuronOutput(s[sInS0], yj + kS0);
    values[3 * n + j] = neuro::oscillatorOutput(yj[kV]);
    if (slopes) {
      slopes[j] = slopes[n + j] = slopes[2 * n + j] = kNaN;  // biproper: estimated
      slopes[3 * n + j] = ydot ? neuro::oscillatorOutputSlope(yj[kV], ydot[kStates * j + kV]) : 0.0;
    }
  }
}

void SpinalCircuitBlock::derivatives(const EvalContext& ctx, const double* y, double* ydot) const {
  for (std::size_t j = 0; j < p_.units; ++j) {
    const double* yj = y + kStates * j;
    double* dj = ydot + kStates * j;
    const double* s = ctx.scratch + 6 * j;
    neuro::spinalNeuronDot(s[sInAlpha], yj + kAlpha, dj + kAlpha);
    neuro::spinalNeuronDot(s[sInGamma], yj + kGamma, dj + kGamma);
    neuro::spinalNeuronDot(s[sInS0], yj + kS0, dj + kS0);
    neuro::oscillatorDot(p_.oscillator, yj[kV], yj[kU], s[sTactile], s[sMuscle], dj + kV, dj + kU);
  }
}

// Update state: [count, head, sums (M), ring (N × M)], M = 2n + 2K values per sample
// (y_α, x_D(α), y_NO, IN_D(NO)).
std::size_t SpinalCircuitBlock::updateStateSize() const {
  if (!(p_.learn && p_.tactile > 0)) return 0;
  const std::size_t M = 2 * p_.units + 2 * p_.tactile;
  return 2 + M + (p_.exponential_mean ? 0 : windowSamples() * M);
}

void SpinalCircuitBlock::initialParams(std::mt19937_64& rng, double* W, double* st) const {
  const std::size_t n = p_.units, K = p_.tactile;
  if (K == 0) return;
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  for (std::size_t i = 0; i < 2 * n * K; ++i) W[i] = u(rng);
  normaliseRows(W, n, K);
  normaliseRows(W + n * K, n, K);
  const std::size_t size = updateStateSize();
  for (std::size_t i = 0; i < size; ++i) st[i] = 0.0;
}

void SpinalCircuitBlock::update(const EvalContext& ctx, const double* y, double* W, double* st) const {
  const std::size_t n = p_.units, K = p_.tactile, M = 2 * n + 2 * K, N = windowSamples();
  // The current sample: y_α, x_D, y_NO, IN_D.
  double* sums = st + 2;
  double* ring = st + 2 + M;
  const double count = st[0];
  const auto head = static_cast<std::size_t>(st[1]);
  std::vector<double> cur(M);  // between steps: allocation is allowed here
  const double* x_merkel = ctx.delayed + kReadsPerUnit * n;
  const double* x_in = x_merkel + K;
  for (std::size_t j = 0; j < n; ++j) {
    cur[j] = ctx.scratch[6 * j + sYAlpha];
    cur[n + K + j] = neuro::oscillatorOutput(y[kStates * j + kV]);
  }
  for (std::size_t k = 0; k < K; ++k) {
    cur[n + k] = x_merkel[k];
    cur[2 * n + K + k] = x_in[k];
  }
  // With exponential means, `sums` holds the means themselves (count is 1 once started).
  // Hebbian covariance step against the means of the previous T seconds (none yet: no step).
  if (count > 0) {
    const double step = p_.eta * p_.interval;
    for (int m = 0; m < 2; ++m) {
      double* Wm = W + m * n * K;
      const double* yv = cur.data() + m * (n + K);
      const double* xv = yv + n;
      const double* ym = sums + m * (n + K);
      const double* xm = ym + n;
      for (std::size_t j = 0; j < n; ++j) {
        const double dy = yv[j] - ym[j] / count;
        for (std::size_t k = 0; k < K; ++k) Wm[j * K + k] += step * dy * (xv[k] - xm[k] / count);
      }
      normaliseRows(Wm, n, K);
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

}  // namespace fetalsim::dynamics
