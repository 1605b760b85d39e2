#pragma once
// Spinal circuit (MODEL.md §5, M10 Fig. 7; KS06 Fig. 8) as one ODE block, the adapter of
// neuro/spinal_circuit.h (the wiring and gains of one unit) and neuro/covariance_learning.h
// (the learning of the tactile weights): one unit per muscle j with an α motor neuron, a γ
// motor neuron, a spindle interneuron S0 (each the spinal-neuron filter, 2 states) and a BVP
// oscillator NO (v, u): 8 states per unit. This block owns the state layout, the delayed
// reads (Ia, Ib at the afferent delay; S0 and NO at D_LR; the tactile drives at D_α and
// D_NO), the exported signals and the weights' place in the run's discrete data (W_α then
// W_NO, each units × tactile), and learns between steps every `interval` seconds with
// y = y_α for W_α and y = y_NO for W_NO. Initial W: U(−1, 1), rows normalised, from the run's
// seed.
//
// The tactile drives are recorded signals (OdeBlock::recordedSignalNames): per unit
// s_α,j = Σ_k W_α[j,k]·x_k and s_NO,j = Σ_k W_NO[j,k]·IN_k, formed once per recorded step as
// dense products with their slopes, and read at t − D_α and t − D_NO: the drive at t is
// W(t − D)·x(t − D), the weights as they were when the signal was recorded (docs/choices.md,
// "The tactile drive"). The delay lines then carry 2n columns instead of 2K, and no RHS
// evaluation touches W. The products run in single precision, on a float copy of W that the
// block's workspace keeps until the weights change (docs/choices.md, "The tactile drive in
// single precision").
//
// The learning reads x(t − D_α) and IN(t − D_NO) at its update times t = k·interval from a
// record of its own (in the update state): x and IN at the last updates, read at t − D (exact
// when D is a multiple of the interval, as by default; otherwise linear between the two
// update times around t − D). Before t = 0 the record holds 0, the skin's rest output.

#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "dynamics/ode_block.h"
#include "neuro/covariance_learning.h"
#include "neuro/oscillator.h"
#include "neuro/spinal_circuit.h"

namespace fetalsim::dynamics {

struct SpinalCircuitParams {
  std::string name = "circuit";
  std::size_t units = 12;
  std::size_t tactile = 0;  ///< number of tactile points (Merkel cells and INs)
  /// The tactile drives as float products on a float copy of W (true) or in double.
  bool single_precision_drives = true;
  neuro::OscillatorParams oscillator;
  double d_alpha = 0.010;   ///< s
  double d_no = 0.050;      ///< s
  double d_lr = 0.050;      ///< s, long-root delay of S0 → NO and NO → α
  double afferent_delay = 0.010;  ///< Ia, Ib → S0, α
  neuro::CircuitGains gains;
  std::string ia_signal = "muscles.ia", ib_signal = "muscles.ib";
  std::string merkel_signal = "skin.merkel", in_signal = "skin.in";
  bool learn = true;
  neuro::CovarianceLearningParams learning;
  /// The oscillators' initial state: false: v ~ U[−0.1, 0], u = 0 (MODEL.md §5.2); true: each
  /// at the fixed point for its inputs at t = 0 (no touch, the neurons at rest: S0 = 0, so
  /// I_muscle = muscle_offset), v jittered by U[−rest_jitter, rest_jitter].
  bool oscillators_at_rest = false;
  double rest_jitter = 0.005;
  /// A start from given rates (the quiescent state, dynamics/rest_state.h): per unit the α, γ
  /// and S0 rates and the oscillator's (v, u); v jittered as above. Overrides the two above
  /// when not empty (size `units`).
  struct UnitStart {
    double y_alpha = 0, y_gamma = 0, y_s0 = 0, v = 0, u = 0;
  };
  std::vector<UnitStart> start;
};

class SpinalCircuitBlock : public OdeBlock {
 public:
  static constexpr std::size_t kStates = 8;
  explicit SpinalCircuitBlock(SpinalCircuitParams p);
  std::string name() const override { return p_.name; }
  std::size_t stateSize() const override { return kStates * p_.units; }
  std::vector<std::string> stateNames() const override;
  void stateScales(double* scale) const override;
  /// One unit's 8 states couple within an evaluation only to each other: the other units,
  /// the muscles and the skin reach them through delays.
  std::size_t jacobianGroupSize() const override { return kStates; }
  void initialState(std::mt19937_64& rng, double* y0) const override;
  /// 6 per unit from sense(); then the learning's current sample (update(), no allocation).
  std::size_t scratchSize() const override { return 6 * p_.units + (learning_ ? learning_->sampleSize() : 0); }
  std::vector<std::string> signalNames() const override;
  void signals(const EvalContext& ctx, const double* y, const double* ydot, double* values,
               double* slopes) const override;
  std::vector<DelayedRead> delayedReads() const override;
  std::vector<std::string> recordedSignalNames() const override;
  std::vector<std::string> recordedInputs() const override;
  void recordedSignals(const EvalContext& ctx, const double* in_values, const double* in_slopes, double* values,
                       double* slopes) const override;
  void derivatives(const EvalContext& ctx, const double* y, double* ydot) const override;
  /// The float copy of W for the tactile drives (none without tactile points or in double).
  std::unique_ptr<BlockWorkspace> makeWorkspace() const override;

  std::size_t paramSize() const override { return 2 * p_.units * p_.tactile; }
  std::size_t updateStateSize() const override;
  void initialParams(std::mt19937_64& rng, double* params, double* update_state) const override;
  /// "W_alpha" then "W_no", each units × tactile (row j: unit j; column k: tactile point k).
  std::vector<MatrixShape> paramMatrices() const override {
    return {{"W_alpha", p_.units, p_.tactile, {}, {}}, {"W_no", p_.units, p_.tactile, {}, {}}};
  }
  double updateInterval() const override { return learning_ ? p_.learning.interval : 0.0; }
  void update(const EvalContext& ctx, const double* y, double* params, double* update_state) const override;
  std::vector<std::string> updateInputs() const override;

  const SpinalCircuitParams& params() const { return p_; }

 private:
  SpinalCircuitParams p_;
  std::optional<neuro::CovarianceLearning> learning_;  // if it learns (and has tactile points)
  // The learning's record of past tactile vectors (x and IN at update times): per signal kind
  // the whole updates in D / interval (m), the fraction left (r), the record's length.
  struct Record {
    long m = 0;
    double r = 0;
    std::size_t length = 0;
  };
  Record rec_alpha_, rec_no_;
  std::size_t recordOffset() const { return learning_ ? learning_->stateSize() : 0; }
};

}  // namespace fetalsim::dynamics
