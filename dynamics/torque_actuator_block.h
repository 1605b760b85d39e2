#pragma once
// The test actuator (issue 9): scripted joint torques from the scenario, so that the passive
// body (no muscles) can be driven through self-contact and wall contact. An ODE block without
// states that applies generalized forces (mobility forces conjugate to u) at one joint
// coordinate each: for a pin joint its angle, for a universal joint angle_x or angle_y, for a
// ball joint a torque about the x, y or z axis of the joint's F frame (on the parent; u of a
// ball joint is w_FM in F), equal and opposite on the parent and the segment.
//
// Every shape is switched on and off by raised-cosine edges of length `rise`, so the torque
// is C¹ in time (CVODE sees no jump) unless rise = 0, where it jumps at start and stop (the
// error test then pays a few rejected steps at each jump).

#include <string>
#include <vector>

#include "dynamics/ode_block.h"

namespace fetalsim::dynamics {

enum class TorqueShape { Step, Sine, Ramp, Pulse };

/// One scripted torque. Times in s, amplitude in N·m, frequency in Hz, phase in rad.
struct ScriptedTorque {
  std::string name;         ///< the scenario table's name (torque.<name>)
  std::size_t mobility = 0;  ///< index into u
  TorqueShape shape = TorqueShape::Step;
  double amplitude = 0;
  double frequency = 1;
  double phase = 0;
  double start = 0;
  double stop = 0;   ///< 0: never (on to the end of the run)
  double rise = 0.05;
  double width = 0.2;  ///< pulse: the bump's length
};

/// The on/off envelope: 0 before start, a raised-cosine rise over [start, start + rise], 1,
/// a raised-cosine fall over [stop - rise, stop], 0 after stop (stop = 0: no fall).
double torqueEnvelope(const ScriptedTorque& s, double t);
/// The torque at time t (N·m):
///   step:  A·e(t)
///   sine:  A·e(t)·sin(2π f (t − start) + phase)
///   ramp:  A·e(t)·(t − start)/(stop − start)         (rises linearly, falls at stop)
///   pulse: A·e(t)·b(τ): raised-cosine bumps b(τ) = ½(1 − cos 2πτ/width) for τ < width, else 0,
///          τ = (t − start − phase/(2πf)) mod (1/f); f = 0: one bump at start.
double scriptedTorque(const ScriptedTorque& s, double t);

class TorqueActuatorBlock : public OdeBlock {
 public:
  /// Throws std::invalid_argument naming the torque when its times are inconsistent (stop
  /// not after start + 2·rise, a ramp without stop).
  explicit TorqueActuatorBlock(std::vector<ScriptedTorque> torques);
  std::string name() const override { return "actuator"; }
  std::size_t stateSize() const override { return 0; }
  std::vector<std::string> stateNames() const override { return {}; }
  void initialState(std::mt19937_64&, double*) const override {}
  double stateOutputRate() const override { return 0.0; }
  void derivatives(const EvalContext&, const double*, double*) const override {}
  bool appliesForces() const override { return true; }
  void forces(const EvalContext& ctx, const double* y, ForceBuffer& out) const override;
  const std::vector<ScriptedTorque>& torques() const { return torques_; }

 private:
  std::vector<ScriptedTorque> torques_;
};

}  // namespace fetalsim::dynamics
