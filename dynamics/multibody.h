#pragma once
// The mechanical part of the model: a Simbody multibody tree built once from a
// BodyDescription, used as an evaluator (set q, u; realize; read q̇, u̇). Simbody types stay
// in multibody.cc; this header is plain C++ and Eigen.
//
// Intrinsic force sources (each into its own buffer): gravity at the segments' centres of
// mass, smooth stiff joint limits, joint springs. Other sources (muscles, contact) come from
// the ODE blocks through the pipeline.

#include <cstddef>
#include <memory>
#include <string>
#include <vector>

#include "dynamics/body.h"
#include "dynamics/forces.h"
#include "dynamics/kinematics.h"

namespace fetalsim::dynamics {

class Multibody {
 public:
  explicit Multibody(const BodyDescription& body);
  ~Multibody();
  Multibody(const Multibody&) = delete;
  Multibody& operator=(const Multibody&) = delete;

  std::size_t nq() const;
  std::size_t nu() const;
  std::size_t segments() const;
  const BodyDescription& description() const;
  std::vector<std::string> coordinateNames() const;  ///< nq names
  std::vector<std::string> speedNames() const;       ///< nu names
  /// Number of each joint type, for `fetalsim info`.
  std::string summary() const;

  /// Per-evaluation scratch: a Simbody State and force vectors. One per workspace.
  struct Scratch;
  std::unique_ptr<Scratch, void (*)(Scratch*)> makeScratch() const;

  /// The initial (q, u) of the description.
  void initialState(double* q, double* u) const;
  /// Typical magnitudes of q and u (OdeBlock::stateScales): 1 rad (and 1 for a quaternion's
  /// components) and 1 rad/s; a free or slider joint's translations 0.01 m and 0.01 m/s.
  void stateScales(double* q, double* u) const;

  // --- RHS stages, in call order -----------------------------------------------------------
  /// Stage 1: set t and q, realize Position, fill the segments' poses.
  void setPositions(Scratch& s, double t, const double* q, BodyKinematics& kin) const;
  /// Stage 3: set u, realize Velocity, fill the segments' velocities; writes q̇.
  void setVelocities(Scratch& s, const double* u, BodyKinematics& kin, double* qdot) const;
  /// The segments' poses and velocities of setPositions() and setVelocities() from q and u
  /// alone, by the tree's own forward kinematics (no Simbody state, no q̇): for the sensors
  /// between steps, which need nothing else of the tree. Equal to Simbody's within rounding
  /// (tested to 1e-14 m, 1e-14 m/s and 1e-14 rad/s on trees of every joint type); a sense
  /// costs about a twentieth of Simbody's realize (docs/performance.md).
  void forwardKinematics(const double* q, const double* u, BodyKinematics& kin) const;
  /// Stage 7 (intrinsic sources): gravity, joint limits, joint springs.
  void gravityForces(const BodyKinematics& kin, ForceBuffer& out) const;
  void limitForces(const double* q, const double* u, ForceBuffer& out) const;
  void springForces(const double* q, const double* u, ForceBuffer& out) const;
  /// Stage 8: u̇ from the summed applied forces (articulated-body algorithm).
  void accelerations(Scratch& s, const ForceBuffer& total, double* udot) const;
  /// Each segment's angular acceleration and its origin's acceleration in ground (6 per
  /// segment: αx αy αz ax ay az) for the given u̇; requires setVelocities() on this scratch.
  void bodyAccelerations(Scratch& s, const double* udot, double* A) const;

  // --- energy (validation) -------------------------------------------------------------------
  /// Requires setVelocities() on this scratch.
  double kineticEnergy(const Scratch& s) const;
  double gravityPotential(const BodyKinematics& kin) const;  ///< -Σ m g·p_com
  double limitPotential(const double* q) const;
  double springPotential(const double* q) const;

  /// q̇ = N(q)·u for the given q and u (semi-implicit Euler's position update): sets t and q
  /// on the scratch, realizes Position and multiplies by N. nq values into qdot.
  void multiplyByN(Scratch& s, double t, const double* q, const double* u, double* qdot) const;

  /// Renormalise the quaternions in q (checkpoints and restarts).
  void normalizeQuaternions(double* q) const;

  /// Kinetic energy computed with Simbody's CPodes integrator path (tests of the symbol
  /// separation between Simbody's bundled CPodes and SUNDIALS): integrates the passive tree
  /// with gravity from its initial state to t_end with CPodes at rtol, returns the final q.
  std::vector<double> integrateWithCPodes(double t_end, double rtol) const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace fetalsim::dynamics
