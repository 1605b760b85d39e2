#include "dynamics/spinal_circuit_block.h"

#include <Eigen/Core>

#include <cstdint>
#include <cmath>
#include <limits>
#include <memory>
#include <stdexcept>

namespace fetalsim::dynamics {

namespace {
enum : std::size_t { kAlpha = 0, kGamma = 2, kS0 = 4, kV = 6, kU = 7 };
// Scratch per unit: the clipped inputs of α, γ, S0, the NO's tactile and muscle inputs, y_α.
enum : std::size_t { sInAlpha = 0, sInGamma = 1, sInS0 = 2, sTactile = 3, sMuscle = 4, sYAlpha = 5 };
constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

// Read layout: per unit Ia, Ib, y_S0 (D_LR), y_NO (D_LR); then per unit the tactile drives
// s_α (D_α), then s_NO (D_NO).
enum : std::size_t { rIa = 0, rIb = 1, rS0 = 2, rNO = 3, kReadsPerUnit = 4 };

}  // namespace

SpinalCircuitBlock::SpinalCircuitBlock(SpinalCircuitParams p) : p_(std::move(p)) {
  if (p_.units == 0) throw std::invalid_argument("circuit: no units");
  if (!p_.start.empty() && p_.start.size() != p_.units)
    throw std::invalid_argument("circuit: a start state per unit, or none");
  if (p_.learn && !(p_.learning.interval > 0 && p_.learning.window >= p_.learning.interval))
    throw std::invalid_argument("circuit: learning needs 0 < interval <= window");
  if (p_.learn && p_.tactile > 0) {
    learning_.emplace(p_.learning, 2, p_.units, p_.tactile);
    auto record = [&](double delay) {
      Record r;
      const double a = delay / p_.learning.interval;
      r.m = static_cast<long>(std::floor(a + 1e-9));
      r.r = a - static_cast<double>(r.m);
      if (r.r < 1e-9) r.r = 0.0;
      r.length = static_cast<std::size_t>(r.m) + 2;
      return r;
    };
    rec_alpha_ = record(p_.d_alpha);
    rec_no_ = record(p_.d_no);
  }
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
  // Neurons at rest; oscillators v ~ U[−0.1, 0], u = 0 (MODEL.md §5.2 CHOICE), or at their
  // fixed point for the inputs at t = 0 with a jitter in v, or every unit at the given rates
  // (a neuron's filter at the steady state of a constant input: w1 = input, w2 = 0).
  std::uniform_real_distribution<double> v0(-0.1, 0.0), jitter(-p_.rest_jitter, p_.rest_jitter);
  if (!p_.start.empty()) {
    for (std::size_t j = 0; j < p_.units; ++j) {
      const SpinalCircuitParams::UnitStart& s = p_.start[j];
      double* y = y0 + kStates * j;
      for (std::size_t k = 0; k < 6; ++k) y[k] = 0.0;
      y[kAlpha] = s.y_alpha;
      y[kGamma] = s.y_gamma;
      y[kS0] = s.y_s0;
      y[kV] = s.v + jitter(rng);
      y[kU] = s.u;
    }
    return;
  }
  double v_rest = 0, u_rest = 0;
  if (p_.oscillators_at_rest) neuro::oscillatorRest(p_.oscillator, 0.0, p_.gains.muscle_offset, &v_rest, &u_rest);
  for (std::size_t j = 0; j < p_.units; ++j) {
    double* y = y0 + kStates * j;
    for (std::size_t k = 0; k < 6; ++k) y[k] = 0.0;
    y[kV] = p_.oscillators_at_rest ? v_rest + jitter(rng) : v0(rng);
    y[kU] = p_.oscillators_at_rest ? u_rest : 0.0;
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
  if (p_.tactile > 0) {
    for (std::size_t j = 0; j < p_.units; ++j) r.push_back({p_.name + ".tactile_alpha" + std::to_string(j), p_.d_alpha});
    for (std::size_t j = 0; j < p_.units; ++j) r.push_back({p_.name + ".tactile_no" + std::to_string(j), p_.d_no});
  }
  return r;
}

std::vector<std::string> SpinalCircuitBlock::recordedSignalNames() const {
  std::vector<std::string> n;
  if (p_.tactile == 0) return n;
  for (const char* kind : {"tactile_alpha", "tactile_no"})
    for (std::size_t j = 0; j < p_.units; ++j) n.push_back(kind + std::to_string(j));
  return n;
}

std::vector<std::string> SpinalCircuitBlock::recordedInputs() const {
  std::vector<std::string> n;
  for (std::size_t k = 0; k < p_.tactile; ++k) n.push_back(p_.merkel_signal + std::to_string(k));
  for (std::size_t k = 0; k < p_.tactile; ++k) n.push_back(p_.in_signal + std::to_string(k));
  return n;
}

std::vector<std::string> SpinalCircuitBlock::updateInputs() const {
  return learning_ ? recordedInputs() : std::vector<std::string>{};
}

namespace {
using RowMajorF = Eigen::Matrix<float, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;

// The tactile drives' single-precision operands: W_α and W_NO as floats (converted again only
// when the weights change: a learning update, a start, a restore), and x, ẋ, IN, İN.
struct CircuitWorkspace : BlockWorkspace {
  RowMajorF W[2];
  Eigen::VectorXf in, slope, out;
  const double* source = nullptr;  // the params the copy was made from, and when
  std::uint64_t epoch = 0;
};
}  // namespace

std::unique_ptr<BlockWorkspace> SpinalCircuitBlock::makeWorkspace() const {
  if (p_.tactile == 0 || !p_.single_precision_drives) return nullptr;
  auto ws = std::make_unique<CircuitWorkspace>();
  const auto N = static_cast<Eigen::Index>(p_.units), K = static_cast<Eigen::Index>(p_.tactile);
  for (auto& W : ws->W) W.resize(N, K);
  ws->in.resize(K);
  ws->slope.resize(K);
  ws->out.resize(N);
  return ws;
}

// s_α,j = Σ_k W_α[j,k]·x_k and s_NO,j = Σ_k W_NO[j,k]·IN_k with their slopes.
void SpinalCircuitBlock::recordedSignals(const EvalContext& ctx, const double* in, const double* in_slopes,
                                         double* values, double* slopes) const {
  const std::size_t n = p_.units, K = p_.tactile;
  if (K == 0) return;
  // The drives and their slopes: W·x and W·ẋ for both matrices, as dense products (Eigen's
  // vectorised GEMV). In the fetus nearly every point feels something (the wall and the
  // fluid: 1,430-1,500 of 1,542 were non-zero over the first second), so skipping the silent
  // ones saved nothing. In single precision (the default) the four products take 116 µs
  // instead of double's 311 µs on the fetus (4 lanes per SSE2 operation instead of 2, half of
  // W's 4.9 MB to read); the sums are then within about 1e-6 of Σ|w·x| (docs/choices.md).
  using RowMajor = Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;
  const auto N = static_cast<Eigen::Index>(n), KK = static_cast<Eigen::Index>(K);
  if (!p_.single_precision_drives) {
    for (std::size_t m = 0; m < 2; ++m) {
      const Eigen::Map<const RowMajor> W(ctx.params + m * n * K, N, KK);
      Eigen::Map<Eigen::VectorXd>(values + m * n, N).noalias() = W * Eigen::Map<const Eigen::VectorXd>(in + m * K, KK);
      Eigen::Map<Eigen::VectorXd>(slopes + m * n, N).noalias() =
          W * Eigen::Map<const Eigen::VectorXd>(in_slopes + m * K, KK);
    }
    return;
  }
  auto& ws = workspaceOf<CircuitWorkspace>(ctx);
  if (ws.source != ctx.params || ws.epoch != ctx.params_epoch) {
    for (std::size_t m = 0; m < 2; ++m) ws.W[m] = Eigen::Map<const RowMajor>(ctx.params + m * n * K, N, KK).cast<float>();
    ws.source = ctx.params;
    ws.epoch = ctx.params_epoch;
  }
  for (std::size_t m = 0; m < 2; ++m) {
    ws.in = Eigen::Map<const Eigen::VectorXd>(in + m * K, KK).cast<float>();
    ws.slope = Eigen::Map<const Eigen::VectorXd>(in_slopes + m * K, KK).cast<float>();
    ws.out.noalias() = ws.W[m] * ws.in;
    Eigen::Map<Eigen::VectorXd>(values + m * n, N) = ws.out.cast<double>();
    ws.out.noalias() = ws.W[m] * ws.slope;
    Eigen::Map<Eigen::VectorXd>(slopes + m * n, N) = ws.out.cast<double>();
  }
}

// Stage 6b: every neuron's input and output (the outputs are the block's signals; the inputs
// go to the scratch for the derivatives).
void SpinalCircuitBlock::signals(const EvalContext& ctx, const double* y, const double* ydot, double* values,
                                 double* slopes) const {
  const std::size_t n = p_.units;
  const double* s_alpha = p_.tactile > 0 ? ctx.delayed + kReadsPerUnit * n : nullptr;
  for (std::size_t j = 0; j < n; ++j) {
    const double* yj = y + kStates * j;
    const double* rd = ctx.delayed + kReadsPerUnit * j;
    neuro::UnitReads r;
    r.ia = rd[rIa];
    r.ib = rd[rIb];
    r.y_s0 = rd[rS0];
    r.y_no = rd[rNO];
    if (s_alpha) {
      r.tactile_alpha = s_alpha[j];
      r.tactile_no = s_alpha[n + j];
    }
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
// Then the record: rec_alpha_.length vectors of x, rec_no_.length vectors of IN (K each).
std::size_t SpinalCircuitBlock::updateStateSize() const {
  return learning_ ? learning_->stateSize() + (rec_alpha_.length + rec_no_.length) * p_.tactile : 0;
}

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
  for (std::size_t j = 0; j < n; ++j) {
    cur[j] = ctx.scratch[6 * j + sYAlpha];
    cur[n + K + j] = neuro::oscillatorOutput(y[kStates * j + kV]);
  }
  // This update's place k (t = k·interval), x and IN now into the record, then the delayed
  // vectors from it: slot of update j is j mod length; the slots of j <= 0 still hold 0.
  const long k_now = std::lround(ctx.t / p_.learning.interval);
  double* rec_x = st + recordOffset();
  double* rec_in = rec_x + rec_alpha_.length * K;
  auto slot = [](long j, std::size_t length) {
    const long L = static_cast<long>(length);
    return static_cast<std::size_t>(((j % L) + L) % L);
  };
  std::copy(ctx.update_inputs, ctx.update_inputs + K, rec_x + slot(k_now, rec_alpha_.length) * K);
  std::copy(ctx.update_inputs + K, ctx.update_inputs + 2 * K, rec_in + slot(k_now, rec_no_.length) * K);
  auto delayed = [&](const Record& r, const double* record, double* out) {
    const double* a = record + slot(k_now - r.m, r.length) * K;
    if (r.r == 0.0) {
      std::copy(a, a + K, out);
      return;
    }
    const double* b = record + slot(k_now - r.m - 1, r.length) * K;
    for (std::size_t i = 0; i < K; ++i) out[i] = (1.0 - r.r) * a[i] + r.r * b[i];
  };
  delayed(rec_alpha_, rec_x, cur + n);
  delayed(rec_no_, rec_in, cur + 2 * n + K);
  learning_->update(cur, W, st);
}

}  // namespace fetalsim::dynamics
