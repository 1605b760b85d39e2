#pragma once
// The He et al. (2001) muscle as given in Kuniyoshi & Sangawa (2006) §3.3-3.5 and appendix
// (MODEL.md §4.1-4.2): activation dynamics, force-length, force-velocity and passive
// force. Free functions over plain numbers. Lengths are normalised by the natural length
// (l = L/L0); the reference muscle of He et al. is 0.05 m long, so x = 0.05·l is its length in
// metres and v = 0.05·(dl/dt)/Vmax its normalised lengthening speed (v > 0 lengthening).

namespace fetalsim::muscles {

struct MuscleParams {
  double f_max = 100.0;  ///< N (KS06's one-joint model); fetal: 9.8·6.3·PCSA[cm²]
  double v_max = 0.25;   ///< m/s
  double l0 = 0.05;      ///< natural length, m
};

/// Activation dynamics (MODEL.md §4.1). m = 150·y_α is the motor neuron rate (pulses/s);
/// q is the filtered rate (pulses/s), a the activation in [0, 1].
///   dq/dt = 6π·(m − q);  u = q²/(30² + q²);  da/dt = 22·(1 − 0.51·a)²·(u − a)
inline double activationRateDot(double m, double q) { return 6.0 * 3.14159265358979323846 * (m - q); }
inline double activationDrive(double q) { return q * q / (900.0 + q * q); }
inline double activationDot(double u, double a) {
  const double k = 1.0 - 0.51 * a;
  return 22.0 * k * k * (u - a);
}

/// Force-length: fl(l) = exp(−(|l^2.8286 − 1| / 0.6182)^2.3680); fl(1) = 1.
double forceLength(double l);
/// Force-velocity: (1 + 7.3125 v)/(1 + 4.0625 v) for v >= 0 (lengthening, up to 1.8);
/// (1 + v)/(1 − 2.25 v) for v < 0, floored at 0 for v < −1 (MODEL.md CHOICE).
double forceVelocity(double v);
/// Passive force fp (in % of Fmax) and its damping Bp, functions of x = 0.05·l.
double passiveForce(double l);
double passiveDamping(double l);

/// Tension (N): F = Fmax·(a·fl(l)·fv(v) + (fp(l) + Bp(l)·v)/100), never negative.
double muscleForce(const MuscleParams& p, double a, double l, double v);

/// v from the lengthening rate of the muscle-tendon path dL/dt (m/s):
/// v = 0.05·(dL/dt / L0) / Vmax.
inline double normalisedVelocity(const MuscleParams& p, double dLdt) { return 0.05 * (dLdt / p.l0) / p.v_max; }

}  // namespace fetalsim::muscles
