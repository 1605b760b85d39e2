#pragma once
// Muscle bank: the muscles/ kernels as one ODE block. Per muscle, 9 states: the filtered motor
// rate q and activation a (MODEL.md §4.1), the spindle's intrafusal length and its Ia filter
// (3; §4.3), the tendon organ's Ib filter (3; §4.4). Paths are straight lines between
// attachment points through optional via points, on segments or ground; their length and
// lengthening rate come from the kinematics (sense stage); the tension acts along the path.
//
// Reads (10 ms each, MODEL.md §5.3): the α rate (activation and fusimotor drive 0.5·α) and
// the γ rate (fusimotor 1.0·γ). Exports ia_j (normalised Ia = Ia/150, exact slope) and ib_j
// (normalised Ib; biproper, slope estimated by the delay line).

#include <string>
#include <vector>

#include <Eigen/Core>

#include "dynamics/ode_block.h"
#include <Eigen/Geometry>

#include "muscles/muscle.h"
#include "muscles/path_wrap.h"
#include "muscles/spindle.h"
#include "muscles/tendon_organ.h"

namespace fetalsim::dynamics {

struct PathPoint {
  int segment = -1;  ///< -1: ground
  Eigen::Vector3d point = Eigen::Vector3d::Zero();  ///< in the segment (or ground) frame
};

/// A wrapping surface on a segment (muscles/path_wrap.h): its frame in the segment.
struct PathWrap {
  int segment = -1;
  Eigen::Isometry3d X_BS = Eigen::Isometry3d::Identity();
  muscles::WrapShape shape = muscles::WrapShape::Cylinder;
  double radius = 0;
};

struct MuscleSpec {
  std::string name;
  std::vector<PathPoint> path;  ///< origin, via points..., insertion (at least 2)
  /// Tried in order on each straight piece; the first the piece passes through wraps it.
  std::vector<PathWrap> wraps;
  muscles::MuscleParams params;  ///< l0 = natural length of the path
  /// The initial state (initialState()): the normalised length l = L/L0 in the initial
  /// posture and the α and γ rates held before t = 0 (0: a silent unit).
  double l_init = 1.0, rest_alpha = 0.0, rest_gamma = 0.0;
};

struct MuscleBankParams {
  std::string name = "muscles";
  std::vector<MuscleSpec> muscles;
  muscles::SpindleParams spindle;
  muscles::TendonOrganParams tendon;
  std::string alpha_signal = "circuit.alpha";  ///< + index
  std::string gamma_signal = "circuit.gamma";
  double efferent_delay = 0.010;  ///< α, γ → muscle and spindle
  /// Fusimotor drive i = 150·(alpha_fusimotor·y_α + gamma_fusimotor·y_γ) (MODEL.md §4.3).
  double alpha_fusimotor = 0.5, gamma_fusimotor = 1.0;
  /// The spindles (intrafusal length and Ia filter, 4 states per muscle) outside CVODE's
  /// vector, advanced after each accepted step by an L-stable SDIRK method (muscles/spindle.h)
  /// with its own error control (spindle_tol, m, on each of the 4 states per muscle); their
  /// Ia reaches the circuit through the afferent delay only, which the step never exceeds.
  bool spindles_between_steps = false;
  double spindle_tol = 1e-8;
};

/// Length and lengthening rate of a path of straight pieces at the given kinematics.
void pathLengthAndRate(const std::vector<PathPoint>& path, const BodyKinematics& kin, double* length,
                       double* rate);
/// The same for a muscle, with its wrapping surfaces.
void pathLengthAndRate(const MuscleSpec& m, const BodyKinematics& kin, double* length, double* rate);
/// The path as a polyline in ground: its points, with the tangent points of each wrapped piece
/// between its ends (the arc over the surface between them is not sampled). Not for the RHS.
std::vector<Eigen::Vector3d> pathPolyline(const MuscleSpec& m, const BodyKinematics& kin);

class MuscleBankBlock : public OdeBlock {
 public:
  static constexpr std::size_t kStates = 9;  ///< per muscle, the spindles in the solver
  explicit MuscleBankBlock(MuscleBankParams p);
  std::string name() const override { return p_.name; }
  /// States per muscle in CVODE's vector: 9, or 5 with the spindles between steps.
  std::size_t statesPerMuscle() const { return ns_; }
  std::size_t stateSize() const override { return ns_ * p_.muscles.size(); }
  std::vector<std::string> stateNames() const override;
  void stateScales(double* scale) const override;
  /// One muscle's 9 states couple within an evaluation only to each other and to q, u (its
  /// path); the circuit's α and γ reach them through the efferent delay.
  std::size_t jacobianGroupSize() const override { return ns_; }
  void initialState(std::mt19937_64&, double* y0) const override;
  std::size_t scratchSize() const override { return 4 * p_.muscles.size(); }
  void sense(const EvalContext& ctx, const double* y) const override;
  std::vector<std::string> signalNames() const override;
  void signals(const EvalContext& ctx, const double* y, const double* ydot, double* values,
               double* slopes) const override;
  std::vector<DelayedRead> delayedReads() const override;
  void derivatives(const EvalContext& ctx, const double* y, double* ydot) const override;
  bool appliesForces() const override { return true; }
  void forces(const EvalContext& ctx, const double* y, ForceBuffer& out) const override;
  std::size_t size() const { return p_.muscles.size(); }
  const MuscleBankParams& params() const { return p_; }

  // --- the spindles between steps (spindles_between_steps): z = {t_prev, t_cur, then the 4
  // states of every muscle at t_prev, then at t_cur}.
  std::size_t stepStateSize() const override;
  void initialStepState(double* z) const override;
  std::vector<std::string> stepOutputNames() const override;
  void advanceStepState(StepSense& sense, double t, double* z) const override;
  void sampleStepState(StepSense& sense, double t, const double* z, double* row) const override;
  /// Between steps the spindles read only the muscles' lengths and their rates (at a step's two ends).
  void senseStepState(const EvalContext& ctx, const double* y) const override;
  std::unique_ptr<BlockWorkspace> makeWorkspace() const override;

 private:
  // The spindles from `from` (at t0) to t1 ≤ t_span in adaptive SDIRK steps, the lengths
  // interpolated over the step [t0, t_span]; into `to` (4 per muscle).
  void advanceSpindles(StepSense& sense, const double* from, double t0, double t1, double t_span, double* to) const;
  /// Fusimotor drive i = 150·(alpha_fusimotor·y_α + gamma_fusimotor·y_γ), pulses/s.
  double fusimotor(double y_alpha, double y_gamma) const {
    return 150.0 * (p_.alpha_fusimotor * y_alpha + p_.gamma_fusimotor * y_gamma);
  }
  /// Muscle j's spindle {y, x1, x2, x3} at rest at its initial length for the rates held before t = 0.
  void restingSpindle(std::size_t j, double* s) const;
  MuscleBankParams p_;
  std::size_t ns_ = kStates;  // states per muscle in CVODE's vector
  std::size_t ib_ = 6;        // offset of the Ib filter in them
};

}  // namespace fetalsim::dynamics
