#pragma once
// Spinal circuit (MODEL.md §5, M10 Fig. 7; KS06 Fig. 8) as one ODE block: one unit per muscle
// j with an α motor neuron, a γ motor neuron, a spindle interneuron S0 (each the spinal-neuron
// filter, 2 states) and a BVP oscillator NO (v, u): 8 states per unit. Connections, gains and
// delays as MODEL.md §5.3:
//   α_j in  = y_NO_j(t − D_LR) + 0.04·Ia_j(t − 10 ms) − 1·Ib_j(t − 10 ms) + G_α·Σ_k W_α[j,k]·x_k(t − D_α)
//   γ_j in  = 0.5·y_α_j(t)
//   S0_j in = 0.25·Ia_j(t − 10 ms)
//   NO_j:  I_muscle = −40·y_S0_j(t − D_LR) + 20,  I_tactile = Σ_k W_NO[j,k]·y_IN_k(t − D_NO)
// (the gains and the afferent delay are parameters with these defaults: the model file's [circuit])
// (each neuron's summed input clipped to [0, 1], its output too). x_k are the Merkel outputs,
// y_IN_k the tactile interneurons.
//
// Learning (MODEL.md §6, M10 eq. 2-4), between steps every `interval` seconds:
//   W += η·Δt·(y − ȳ)(x_D − x̄_D)ᵀ,  then each row scaled to unit norm,
// with ȳ, x̄_D boxcar means over the previous T seconds (of the samples taken at each update;
// or exponential running means with time constant T),
// y = y_α for W_α and y_NO for W_NO. Initial W: U(−1, 1), rows normalised, from the run's seed.

#include <string>
#include <vector>

#include "dynamics/ode_block.h"
#include "neuro/oscillator.h"

namespace fetalsim::dynamics {

struct SpinalCircuitParams {
  std::string name = "circuit";
  std::size_t units = 12;
  std::size_t tactile = 0;  ///< number of tactile points (Merkel cells and INs)
  neuro::OscillatorParams oscillator;
  double g_alpha = 0.1;
  double d_alpha = 0.010;   ///< s
  double d_no = 0.050;      ///< s
  double d_lr = 0.050;      ///< s, long-root delay of S0 → NO and NO → α
  double afferent_delay = 0.010;  ///< Ia, Ib → S0, α
  // Wiring gains (MODEL.md §5.3): α in += ia_to_alpha·Ia + ib_to_alpha·Ib; γ in = alpha_to_gamma·y_α;
  // S0 in = ia_to_s0·Ia; I_muscle = s0_to_no·y_S0 + muscle_offset.
  double ia_to_alpha = 0.04, ib_to_alpha = -1.0, alpha_to_gamma = 0.5, ia_to_s0 = 0.25;
  double s0_to_no = -40.0, muscle_offset = 20.0;
  std::string ia_signal = "muscles.ia", ib_signal = "muscles.ib";
  std::string merkel_signal = "skin.merkel", in_signal = "skin.in";
  // Learning.
  bool learn = true;
  double eta = 0.001;        ///< per second of simulated time
  double window = 10.0;      ///< T, s
  double interval = 0.01;    ///< s between updates
  /// Means over the previous T seconds as a boxcar (M10) or an exponential running mean with
  /// time constant T (MODEL.md §6 option): m ← m + (Δt/T)·(x − m), started at the first sample.
  bool exponential_mean = false;
};

class SpinalCircuitBlock : public OdeBlock {
 public:
  static constexpr std::size_t kStates = 8;
  explicit SpinalCircuitBlock(SpinalCircuitParams p);
  std::string name() const override { return p_.name; }
  std::size_t stateSize() const override { return kStates * p_.units; }
  std::vector<std::string> stateNames() const override;
  void initialState(std::mt19937_64& rng, double* y0) const override;
  std::size_t scratchSize() const override { return 6 * p_.units; }
  std::vector<std::string> signalNames() const override;
  void signals(const EvalContext& ctx, const double* y, const double* ydot, double* values,
               double* slopes) const override;
  std::vector<DelayedRead> delayedReads() const override;
  void derivatives(const EvalContext& ctx, const double* y, double* ydot) const override;

  std::size_t paramSize() const override { return 2 * p_.units * p_.tactile; }
  std::size_t updateStateSize() const override;
  void initialParams(std::mt19937_64& rng, double* params, double* update_state) const override;
  double updateInterval() const override { return (p_.learn && p_.tactile > 0) ? p_.interval : 0.0; }
  void update(const EvalContext& ctx, const double* y, double* params, double* update_state) const override;

  const SpinalCircuitParams& params() const { return p_; }
  std::size_t windowSamples() const;

 private:
  SpinalCircuitParams p_;
};

}  // namespace fetalsim::dynamics
