#include "dynamics/rest_state.h"

#include <algorithm>
#include <cmath>

#include "dynamics/root_finding.h"

namespace fetalsim::dynamics {

namespace {
// Every quantity of the unit for a given α rate A, and G(A), the α rate they imply.
UnitRest evaluate(const UnitRestInputs& in, double A) {
  UnitRest r;
  r.y_alpha = A;
  r.y_gamma = neuro::clip01(in.gains.alpha_to_gamma * A);
  const double fusimotor = 150.0 * (in.alpha_fusimotor * A + in.gamma_fusimotor * r.y_gamma);
  r.z = muscles::spindleRestingZ(0.05 * in.length, fusimotor);
  r.ia = in.spindle.gain * r.z / 150.0;
  r.rate = 150.0 * A;
  r.activation = std::min(muscles::activationDrive(r.rate), 1.0);
  r.f_norm = muscles::muscleForce(in.muscle, r.activation, in.length, 0.0) / in.muscle.f_max;
  r.ib = muscles::tendonOrganNormalised(in.tendon, r.f_norm);
  r.y_s0 = neuro::clip01(in.gains.ia_to_s0 * r.ia);
  r.i_muscle = in.gains.s0_to_no * r.y_s0 + in.gains.muscle_offset;
  neuro::oscillatorRest(in.oscillator, 0.0, r.i_muscle, &r.v, &r.u);
  return r;
}
double alphaOf(const UnitRestInputs& in, const UnitRest& r) {
  return neuro::clip01(neuro::oscillatorOutput(r.v) + in.gains.ia_to_alpha * r.ia + in.gains.ib_to_alpha * r.ib);
}
}  // namespace

UnitRest quiescentUnit(const UnitRestInputs& in) {
  const auto h = [&](double A) { return alphaOf(in, evaluate(in, A)) - A; };
  // h(0) >= 0 and h(1) <= 0 (A's image is in [0, 1]): scan upwards for the first sign change.
  constexpr int kScan = 2000;
  double root = 0.0;
  const double h0 = h(0.0);
  if (h0 > 0) {
    root = 1.0;  // the scan's last point, where h ≤ 0 always
    double lo = 0.0, h_lo = h0;
    for (int k = 1; k <= kScan; ++k) {
      const double A = static_cast<double>(k) / kScan, h_A = h(A);
      if (h_A <= 0) {
        root = bracketedRoot(h, lo, A, h_lo, h_A, 1e-14);
        break;
      }
      lo = A, h_lo = h_A;
    }
  }
  UnitRest r = evaluate(in, root);
  // Stability of the oscillator's fixed point: the Jacobian of (dv/dt, du/dt)·τ at (v, u),
  //   [[c·(1 − v²) − δ, −c], [1/c, −b/c]]: stable iff trace < 0 and det > 0.
  const auto& p = in.oscillator;
  const double j11 = p.c * (1.0 - r.v * r.v) - p.delta, j12 = -p.c, j21 = 1.0 / p.c, j22 = -p.b / p.c;
  r.oscillator_stable = (j11 + j22) < 0 && (j11 * j22 - j12 * j21) > 0;
  return r;
}

}  // namespace fetalsim::dynamics
