#pragma once
// Circuit wiring of one spinal unit (MODEL.md §5.3, M10 Fig. 7; KS06 Fig. 8): an α motor
// neuron, a γ motor neuron, a spindle interneuron S0 (spinal-neuron filters) and a BVP
// oscillator NO per muscle j, with inputs
//   α_j in  = y_NO_j(t − D_LR) + g_Ia→α·Ia_j(t − D_aff) + g_Ib→α·Ib_j(t − D_aff) + G_α·Σ_k W_α[j,k]·x_k(t − D_α)
//   γ_j in  = g_α→γ·y_α_j(t)
//   S0_j in = g_Ia→S0·Ia_j(t − D_aff)
//   NO_j:  I_muscle = g_S0→NO·y_S0_j(t − D_LR) + I_offset,  I_tactile = Σ_k W_NO[j,k]·y_IN_k(t − D_NO)
// each neuron's summed input clipped to [0, 1] (and its output, spinal_neuron.h). x_k are the
// Merkel outputs, y_IN_k the tactile interneurons. The delays are the engine's business: these
// kernels take the delayed values as read.

#include <cstddef>

#include "neuro/oscillator.h"
#include "neuro/spinal_neuron.h"

namespace fetalsim::neuro {

/// Wiring gains (MODEL.md §5.3 defaults; the model file's [circuit] and neuro.g_alpha).
struct CircuitGains {
  double g_alpha = 0.1;          ///< G_α, tactile gain into α
  double ia_to_alpha = 0.04;     ///< Ia → α
  double ib_to_alpha = -1.0;     ///< Ib → α
  double alpha_to_gamma = 0.5;   ///< y_α → γ
  double ia_to_s0 = 0.25;        ///< Ia → S0
  double s0_to_no = -40.0;       ///< y_S0 → I_muscle
  double muscle_offset = 20.0;   ///< I_muscle offset
};

/// What unit j reads, already delayed: its muscle's Ia and Ib (D_aff), its own S0 and NO
/// outputs (D_LR), and its two tactile sums Σ_k W_α[j,k]·x_k and Σ_k W_NO[j,k]·y_IN_k.
struct UnitReads {
  double ia = 0, ib = 0, y_s0 = 0, y_no = 0;
  double tactile_alpha = 0, tactile_no = 0;
};

/// A unit's neuron inputs (α, γ, S0 clipped to [0, 1]; the oscillator's I_tactile and
/// I_muscle) and the α output y_α, which the γ input needs.
struct UnitInputs {
  double alpha = 0, gamma = 0, s0 = 0, tactile = 0, muscle = 0, y_alpha = 0;
};

/// Σ_k W_row[k]·x[k] for the two tactile pathways of one unit (rows of W_α and W_NO).
inline void tactileSums(const double* W_alpha_row, const double* W_no_row, const double* x_merkel,
                        const double* y_in, std::size_t K, double* sum_alpha, double* sum_no) {
  double a = 0, n = 0;
  for (std::size_t k = 0; k < K; ++k) {
    a += W_alpha_row[k] * x_merkel[k];
    n += W_no_row[k] * y_in[k];
  }
  *sum_alpha = a;
  *sum_no = n;
}

/// The unit's inputs from its reads; `alpha` is the α neuron's filter state (2 values).
inline UnitInputs unitInputs(const CircuitGains& g, const UnitReads& r, const double* alpha) {
  UnitInputs in;
  in.alpha = clip01(r.y_no + g.ia_to_alpha * r.ia + g.ib_to_alpha * r.ib + g.g_alpha * r.tactile_alpha);
  in.y_alpha = spinalNeuronOutput(in.alpha, alpha);
  in.gamma = clip01(g.alpha_to_gamma * in.y_alpha);
  in.s0 = clip01(g.ia_to_s0 * r.ia);
  in.tactile = r.tactile_no;
  in.muscle = g.s0_to_no * r.y_s0 + g.muscle_offset;
  return in;
}

/// The unit's derivatives: each neuron's filter states (2 values each) and the oscillator's
/// (v, u), for inputs `in`.
inline void unitDot(const OscillatorParams& osc, const UnitInputs& in, const double* alpha, const double* gamma,
                    const double* s0, double v, double u, double* alpha_dot, double* gamma_dot, double* s0_dot,
                    double* v_dot, double* u_dot) {
  spinalNeuronDot(in.alpha, alpha, alpha_dot);
  spinalNeuronDot(in.gamma, gamma, gamma_dot);
  spinalNeuronDot(in.s0, s0, s0_dot);
  oscillatorDot(osc, v, u, in.tactile, in.muscle, v_dot, u_dot);
}

}  // namespace fetalsim::neuro
