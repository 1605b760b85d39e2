#include "dynamics/torque_actuator_block.h"

#include <cmath>
#include <stdexcept>

namespace fetalsim::dynamics {

namespace {
// ½(1 − cos πx) for x in [0, 1]: 0 → 1 with zero slope at both ends.
double raisedCosine(double x) {
  if (x <= 0) return 0.0;
  if (x >= 1) return 1.0;
  return 0.5 * (1.0 - std::cos(M_PI * x));
}
}  // namespace

double torqueEnvelope(const ScriptedTorque& s, double t) {
  if (t < s.start) return 0.0;
  if (s.stop > 0 && t >= s.stop) return 0.0;
  double e = s.rise > 0 ? raisedCosine((t - s.start) / s.rise) : 1.0;
  if (s.stop > 0 && s.rise > 0) e *= raisedCosine((s.stop - t) / s.rise);
  return e;
}

double scriptedTorque(const ScriptedTorque& s, double t) {
  const double e = torqueEnvelope(s, t);
  if (e == 0.0) return 0.0;
  switch (s.shape) {
    case TorqueShape::Step:
      return s.amplitude * e;
    case TorqueShape::Sine:
      return s.amplitude * e * std::sin(2.0 * M_PI * s.frequency * (t - s.start) + s.phase);
    case TorqueShape::Ramp:
      return s.amplitude * e * (t - s.start) / (s.stop - s.start);
    case TorqueShape::Pulse: {
      double tau = t - s.start;
      if (s.frequency > 0) {
        const double period = 1.0 / s.frequency;
        tau = std::fmod(tau - s.phase / (2.0 * M_PI * s.frequency), period);
        if (tau < 0) tau += period;
      }
      if (tau >= s.width) return 0.0;
      return s.amplitude * e * 0.5 * (1.0 - std::cos(2.0 * M_PI * tau / s.width));
    }
  }
  return 0.0;
}

TorqueActuatorBlock::TorqueActuatorBlock(std::vector<ScriptedTorque> torques) : torques_(std::move(torques)) {
  for (const ScriptedTorque& s : torques_) {
    const std::string who = "torque '" + s.name + "'";
    if (s.stop > 0 && s.stop < s.start + 2 * s.rise)
      throw std::invalid_argument(who + ": stop = " + std::to_string(s.stop) +
                                  " s must be at least start + 2·rise = " + std::to_string(s.start + 2 * s.rise) +
                                  " s (or 0: never)");
    if (s.shape == TorqueShape::Ramp && !(s.stop > s.start))
      throw std::invalid_argument(who + ": a ramp needs a stop after its start");
    if (s.shape == TorqueShape::Pulse && s.frequency > 0 && s.width > 1.0 / s.frequency)
      throw std::invalid_argument(who + ": the pulse width " + std::to_string(s.width) +
                                  " s is longer than the period 1/frequency = " + std::to_string(1.0 / s.frequency) + " s");
  }
}

void TorqueActuatorBlock::forces(const EvalContext& ctx, const double*, ForceBuffer& out) const {
  for (const ScriptedTorque& s : torques_) out.mobility[s.mobility] += scriptedTorque(s, ctx.t);
}

}  // namespace fetalsim::dynamics
