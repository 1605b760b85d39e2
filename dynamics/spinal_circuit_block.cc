#include "dynamics/spinal_circuit_block.h"

#include <limits>
#include <stdexcept>

namespace fetalsim::dynamics {

namespace {
enum : std::size_t { kAlpha = 0, kGamma = 2, kS0 = 4, kV = 6, kU = 7 };
// Scratch per unit: the clipped inputs of α, γ, S0, the NO's tactile and muscle inputs, y_α.
enum : std::size_t { sInAlpha = 0, sInGamma = 1, sInS0 = 2, sTactile = 3, sMuscle = 4, sYAlpha = 5 };
constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

// Read layout: per unit Ia, Ib, y_S0 (D_LR), y_NO (D_LR); then per tactile point x (D_α), IN (D_NO).
enum : std::size_t { rIa = 0, rIb = 1, rS0 = 2, rNO = 3, kReadsPerUnit = 4 };
}  // namespace

SpinalCircuitBlock::SpinalCircuitBlock(SpinalCircuitParams p) : p_(std::move(p)) {
  if (p_.units == 0) throw std::invalid_argument("circuit: no units");
  if (p_.learn && !(p_.learning.interval > 0 && p_.learning.window >= p_.learning.interval))
    throw std::invalid_argument("circuit: learning needs 0 < interval <= window");
  if (p_.learn && p_.tactile > 0) learning_.emplace(p_.learning, 2, p_.units, p_.tactile);
}

std::vector<std::string> SpinalCircuitBlock::stateNames() const {
  static const char* s[] = {"alpha_w1", "alpha_w2", "gamma_w1", "gamma_w2", "s0_w1", "s0_w2", "no_v", "no_u"};
  std::vector<std::string> n;
  for (std::size_t j = 0; j < p_.units; ++j)
    for (const char* k : s) n.push_back("unit" + std::to_string(j) + "." + k);
  return n;
}

// Typical magnitudes (docs/integrators.md, measured over 5 s of simple_uneven: the first
// filter states and the oscillators are of order 1, the second filter states 99th
// percentiles 0.03-0.18).
void SpinalCircuitBlock::stateScales(double* scale) const {
  static const double s[kStates] = {1.0, 0.1, 1.0, 0.1, 1.0, 0.1, 1.0, 1.0};
  for (std::size_t j = 0; j < p_.units; ++j)
    for (std::size_t k = 0; k < kStates; ++k) scale[kStates * j + k] = s[k];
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
    neuro::UnitReads r;
    r.ia = rd[rIa];
    r.ib = rd[rIb];
    r.y_s0 = rd[rS0];
    r.y_no = rd[rNO];
    if (W_alpha) neuro::tactileSums(W_alpha + j * K, W_no + j * K, x_merkel, x_in, K, &r.tactile_alpha, &r.tactile_no);
    const neuro::UnitInputs in = neuro::unitInputs(p_.gains, r, yj + kAlpha);
    double* s = ctx.scratch + 6 * j;
    s[sInAlpha] = in.alpha;
    s[sInGamma] = in.gamma;
    s[sInS0] = in.s0;
    s[sTactile] = in.tactile;
    s[sMuscle] = in.muscle;
    s[sYAlpha] = in.y_alpha;
    values[j] = in.y_alpha;
    values[n + j] = neuro::spinalNeuronOutput(in.gamma, yj + kGamma);
    values[2 * n + j] = neuro::spinalNeuronOutput(in.s0, yj + kS0);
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
    neuro::UnitInputs in;
    in.alpha = s[sInAlpha];
    in.gamma = s[sInGamma];
    in.s0 = s[sInS0];
    in.tactile = s[sTactile];
    in.muscle = s[sMuscle];
    neuro::unitDot(p_.oscillator, in, yj + kAlpha, yj + kGamma, yj + kS0, yj[kV], yj[kU], dj + kAlpha, dj + kGamma,
                   dj + kS0, dj + kV, dj + kU);
  }
}

// Update state: the learning's own (neuro/covariance_learning.h), with samples of
// M = 2n + 2K values: y_α, x_D(α), y_NO, IN_D(NO).
std::size_t SpinalCircuitBlock::updateStateSize() const { return learning_ ? learning_->stateSize() : 0; }

void SpinalCircuitBlock::initialParams(std::mt19937_64& rng, double* W, double* st) const {
  const std::size_t n = p_.units, K = p_.tactile;
  if (K == 0) return;
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  for (std::size_t i = 0; i < 2 * n * K; ++i) W[i] = u(rng);
  neuro::normaliseRows(W, n, K);
  neuro::normaliseRows(W + n * K, n, K);
  const std::size_t size = updateStateSize();
  for (std::size_t i = 0; i < size; ++i) st[i] = 0.0;
}

void SpinalCircuitBlock::update(const EvalContext& ctx, const double* y, double* W, double* st) const {
  if (!learning_) return;
  const std::size_t n = p_.units, K = p_.tactile;
  // The current sample: y_α (from this evaluation's signals), x_D, y_NO, IN_D.
  double* cur = ctx.scratch + 6 * n;  // the scratch's tail: no allocation per update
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
  learning_->update(cur, W, st);
}

}  // namespace fetalsim::dynamics
