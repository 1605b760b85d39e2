#pragma once
// The quiescent state of one spinal unit and its muscle with the body held in its initial
// posture (MODEL.md §5.2: "with resting spindles ... the oscillators stay silent"): every
// neuron's filter, the oscillator, the activation, the spindle and the tendon organ at the
// fixed point of their equations for a constant muscle length l and no touch. At a fixed point
// the delays do not matter (a delayed constant is the constant), so the unit reduces to one
// equation in the α motor neuron's rate A:
//   γ = clip(g_αγ·A),  i = 150·(f_α·A + f_γ·γ),  z = z_rest(0.05·l, i),  Ia = gain·z/150,
//   a = u(150·A),  F̄ = F(a, l, v = 0)/Fmax,  Ib = F̄ (÷100 in nA),  S0 = clip(g_IaS0·Ia),
//   I_muscle = g_S0NO·S0 + offset,  (v, u) = the oscillator's fixed point,  y_NO = clip(0.25·v + 0.34),
//   A = clip(y_NO + g_Iaα·Ia + g_Ibα·Ib).
// The lowest root of A − G(A) on [0, 1] is taken (a scan from A = 0, then Brent's method to 1e-14):
// the state the circuit reaches from silence. Whether the oscillator is stable there is a
// separate question (MODEL.md: silent for I_muscle ≳ 5); `oscillator_stable` reports it.

#include "muscles/muscle.h"
#include "muscles/spindle.h"
#include "muscles/tendon_organ.h"
#include "neuro/spinal_circuit.h"

namespace fetalsim::dynamics {

struct UnitRestInputs {
  muscles::MuscleParams muscle;
  muscles::SpindleParams spindle;
  muscles::TendonOrganParams tendon;
  double alpha_fusimotor = 0.5, gamma_fusimotor = 1.0;
  neuro::CircuitGains gains;
  neuro::OscillatorParams oscillator;
  double length = 1.0;  ///< normalised muscle length l = L/L0 in the held posture
};

struct UnitRest {
  double y_alpha = 0, y_gamma = 0, y_s0 = 0;  ///< the three neurons' rates (= their inputs)
  double i_muscle = 0, v = 0, u = 0;           ///< the oscillator's input and fixed point
  double ia = 0, ib = 0;                       ///< normalised afferent rates
  double z = 0;                                ///< spindle sensory-region length (m)
  double rate = 0, activation = 0;             ///< filtered motor rate q and activation a
  double f_norm = 0;                           ///< F/Fmax
  bool oscillator_stable = true;               ///< the oscillator's fixed point is stable
};

/// The unit's quiescent state (see above).
UnitRest quiescentUnit(const UnitRestInputs& in);

}  // namespace fetalsim::dynamics
