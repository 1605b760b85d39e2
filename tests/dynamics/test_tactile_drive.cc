// The spinal circuit's tactile pathways at the cost of what changes: the drives W·x are
// recorded signals (formed once per recorded step, with exact slopes),
// and the learning reads the delayed tactile vectors from a record of its own update times.
#include <doctest/doctest.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <random>
#include <vector>

#include "dynamics/spinal_circuit_block.h"
#include "neuro/covariance_learning.h"
#include "neuro/oscillator.h"
#include "neuro/spinal_circuit.h"

using namespace fetalsim;
using dynamics::SpinalCircuitBlock;
using dynamics::SpinalCircuitParams;

namespace {
// The drives run in single precision: a sum of K products of rounded operands is within
// γ_{K+2}·Σ|w|·|x| of the exact one (γ_m = m·u/(1 − m·u), u = 2⁻²⁴: each operand rounded once,
// each product and partial sum once, in any order), and the result is rounded to double exactly.
void checkDrives(const std::vector<double>& W, const double* in, const double* sl, const double* values,
                 const double* slopes, std::size_t n, std::size_t K) {
  const double u = std::ldexp(1.0, -24), gamma = (K + 2) * u / (1 - (K + 2) * u);
  for (std::size_t m = 0; m < 2; ++m)
    for (std::size_t j = 0; j < n; ++j) {
      const double* w = W.data() + (m * n + j) * K;
      double v = 0, d = 0, av = 0, ad = 0;
      for (std::size_t k = 0; k < K; ++k) {
        v += w[k] * in[m * K + k];
        d += w[k] * sl[m * K + k];
        av += std::abs(w[k] * in[m * K + k]);
        ad += std::abs(w[k] * sl[m * K + k]);
      }
      CHECK(std::abs(values[m * n + j] - v) <= gamma * av);
      CHECK(std::abs(slopes[m * n + j] - d) <= gamma * ad);
    }
}
}  // namespace

TEST_CASE("tactile drive: W·x and W·ẋ equal the sums of the weights times the inputs, quiet points included") {
  SpinalCircuitParams p;
  p.units = 3;
  p.tactile = 6;
  p.learn = false;
  SpinalCircuitBlock block(p);
  REQUIRE(block.recordedSignalNames().size() == 6);
  REQUIRE(block.recordedInputs().size() == 12);
  CHECK(block.recordedInputs()[0] == "skin.merkel0");
  CHECK(block.recordedInputs()[6] == "skin.in0");
  // The drives are read through the delays D_α and D_NO, not the tactile signals themselves.
  const auto reads = block.delayedReads();
  REQUIRE(reads.size() == 4 * 3 + 2 * 3);
  CHECK(reads[12].signal == "circuit.tactile_alpha0");
  CHECK(reads[12].delay == p.d_alpha);
  CHECK(reads[15].signal == "circuit.tactile_no0");
  CHECK(reads[15].delay == p.d_no);

  std::mt19937_64 rng(7);
  std::vector<double> W(block.paramSize());
  block.initialParams(rng, W.data(), nullptr);
  // Quiet points (value and slope 0), a point at 0 that starts to rise (slope only), active ones.
  const double in[12] = {0.0, 0.3, 0.0, 0.7, 0.0, 0.05, 0.0, 0.0, 0.2, 0.9, 0.0, 0.4};
  const double sl[12] = {0.0, -1.0, 2.5, 0.1, 0.0, 0.0, 0.0, 3.0, 0.0, -0.2, 0.0, 0.0};
  auto ws = block.makeWorkspace();
  REQUIRE(ws != nullptr);
  dynamics::EvalContext ctx;
  ctx.params = W.data();
  ctx.workspace = ws.get();
  ctx.params_epoch = 1;
  double values[6], slopes[6];
  block.recordedSignals(ctx, in, sl, values, slopes);
  checkDrives(W, in, sl, values, slopes, 3, 6);

  SUBCASE("new weights under a new epoch are converted again; the same epoch keeps the copy") {
    std::vector<double> W2 = W;
    for (double& w : W2) w = -2 * w + 0.25;
    std::copy(W2.begin(), W2.end(), W.begin());
    double v_same[6], s_same[6];
    block.recordedSignals(ctx, in, sl, v_same, s_same);  // the epoch said nothing changed
    for (std::size_t j = 0; j < 6; ++j) CHECK(v_same[j] == values[j]);
    ctx.params_epoch = 2;
    block.recordedSignals(ctx, in, sl, values, slopes);
    checkDrives(W2, in, sl, values, slopes, 3, 6);
  }
  SUBCASE("in double precision the sums are those of W as stored") {
    p.single_precision_drives = false;
    SpinalCircuitBlock dbl(p);
    CHECK(dbl.makeWorkspace() == nullptr);
    dynamics::EvalContext c2;
    c2.params = W.data();
    dbl.recordedSignals(c2, in, sl, values, slopes);
    for (std::size_t j = 0; j < 3; ++j) {
      double a, n, ad, nd;
      neuro::tactileSums(W.data() + j * 6, W.data() + 18 + j * 6, in, in + 6, 6, &a, &n);
      neuro::tactileSums(W.data() + j * 6, W.data() + 18 + j * 6, sl, sl + 6, 6, &ad, &nd);
      CHECK(values[j] == doctest::Approx(a).epsilon(1e-15));
      CHECK(values[3 + j] == doctest::Approx(n).epsilon(1e-15));
      CHECK(slopes[j] == doctest::Approx(ad).epsilon(1e-15));
      CHECK(slopes[3 + j] == doctest::Approx(nd).epsilon(1e-15));
    }
  }
  SUBCASE("a NaN slope (a signal whose slope the delay line estimates) makes the sum's slope NaN") {
    double sl_nan[12];
    std::memcpy(sl_nan, sl, sizeof sl);
    sl_nan[8] = std::nan("");
    block.recordedSignals(ctx, in, sl_nan, values, slopes);
    CHECK(std::isnan(slopes[3]));
    CHECK_FALSE(std::isnan(slopes[0]));
  }
}

namespace {
// Runs the block's updates at t = k·interval, k = 1..K, with x_k and IN_k given, against the
// covariance learning fed by hand with the samples the delays say: x(t − D_α), IN(t − D_NO),
// linear between update times when D is not a multiple of the interval, 0 before t = 0.
void checkLearningRecord(double d_alpha, double d_no) {
  SpinalCircuitParams p;
  p.units = 2;
  p.tactile = 3;
  p.learn = true;
  p.d_alpha = d_alpha;
  p.d_no = d_no;
  p.learning.eta = 0.7;
  p.learning.interval = 0.01;
  p.learning.window = 0.05;
  SpinalCircuitBlock block(p);
  std::mt19937_64 rng(3);
  std::vector<double> W(block.paramSize()), st(block.updateStateSize());
  block.initialParams(rng, W.data(), st.data());
  neuro::CovarianceLearning ref(p.learning, 2, 2, 3);
  std::vector<double> W_ref = W, st_ref(ref.stateSize(), 0.0);
  auto x = [](long k, std::size_t i) { return k <= 0 ? 0.0 : 0.1 * k + 0.03 * i * i + std::sin(0.7 * k + i); };
  auto z = [](long k, std::size_t i) { return k <= 0 ? 0.0 : 0.5 + 0.2 * std::cos(1.3 * k * (i + 1)); };
  auto delayed = [](auto f, long k, double D, std::size_t i) {
    const double a = D / 0.01;
    const long m = static_cast<long>(std::floor(a + 1e-9));
    const double r = a - m < 1e-9 ? 0.0 : a - m;
    return r == 0.0 ? f(k - m, i) : (1 - r) * f(k - m, i) + r * f(k - m - 1, i);
  };
  std::vector<double> scratch(block.scratchSize(), 0.0), y(block.stateSize(), 0.0), inputs(6);
  for (long k = 1; k <= 12; ++k) {
    for (std::size_t j = 0; j < 2; ++j) {
      scratch[6 * j + 5] = 0.2 + 0.05 * k * (j + 1);  // y_α (the block's scratch after its signals)
      y[SpinalCircuitBlock::kStates * j + 6] = -1.0 + 0.1 * k - 0.3 * j;  // the oscillator's v
    }
    for (std::size_t i = 0; i < 3; ++i) {
      inputs[i] = x(k, i);
      inputs[3 + i] = z(k, i);
    }
    dynamics::EvalContext ctx;
    ctx.t = 0.01 * k;
    ctx.scratch = scratch.data();
    ctx.update_inputs = inputs.data();
    block.update(ctx, y.data(), W.data(), st.data());
    // By hand: [y_α, x_D] for W_α, [y_NO, IN_D] for W_NO.
    double sample[10];
    for (std::size_t j = 0; j < 2; ++j) {
      sample[j] = scratch[6 * j + 5];
      sample[5 + j] = neuro::oscillatorOutput(y[SpinalCircuitBlock::kStates * j + 6]);
    }
    for (std::size_t i = 0; i < 3; ++i) {
      sample[2 + i] = delayed(x, k, d_alpha, i);
      sample[7 + i] = delayed(z, k, d_no, i);
    }
    ref.update(sample, W_ref.data(), st_ref.data());
    for (std::size_t i = 0; i < W.size(); ++i) CHECK(W[i] == doctest::Approx(W_ref[i]).epsilon(1e-14));
  }
}
}  // namespace

TEST_CASE("learning: the delayed tactile vectors come from the record of update times") {
  SUBCASE("D_α, D_NO multiples of the interval (the defaults): exact") { checkLearningRecord(0.010, 0.050); }
  SUBCASE("D_α = 1.5 and D_NO = 3.25 intervals: linear between update times") { checkLearningRecord(0.015, 0.0325); }
}
