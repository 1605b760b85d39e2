#pragma once
// Skin and touch as one ODE block (MODEL.md §2-3), the adapter of contact::PressureField and
// contact::SelfContact: per RHS evaluation each face of the physics skin (SkinPart::mesh, a
// resolution chosen for the forces' accuracy) gets a pressure from the uterine wall and the
// amniotic fluid and its force −p·A·n (the field, in contact/); each tactile point reads the
// pressure at its own position, by the same laws (its depth into the wall and its normal speed
// into the fluid, a second field over the points as faces of zero area; its depth into the
// other segments' signed distance grids), and drives its Merkel cell (1 state) and tactile
// interneuron (the spinal-neuron filter, 2 states). The physics does not depend on where the
// sensors are: forces come from the physics faces only, sensors only probe. This block maps the
// segments' kinematics onto the fields and its 3 states per point onto the Merkel and IN
// kernels.
//
// Exports merkel_k (exact slope) and in_k (biproper; slope estimated by the delay line).
// Self-contact (contact::SelfContact, optional) joins the field: each face's pressure is
// p_fluid + p_wall + p_self, and both segments of a touching pair get their forces.
//
// Where the sensor states live (SkinParams::sensors, scenario key skin.sensors):
// - Solver: in CVODE's vector, under its error control like every other state. The sensor
//   layout then steers the step size, so two layouts give (slightly) different physics.
// - BetweenSteps: outside CVODE. After every accepted step the block advances them itself,
//   exactly for a drive held linear over pieces of the step (first-order hold,
//   dynamics/first_order_hold.h): the Merkel cell and the IN filter are linear, so the cascade
//   (3 states per point) is one LTI system. The pieces come from halving the step where the
//   drive bends (sensor_tol, sensor_refine), the drive sensed at the state from CVODE's
//   interpolant (at the step's end, the accepted state). The states are the block's
//   between-step data (saved by checkpoints); output samples inside a step are the same
//   construction from the step's start to the sample time. The physics is then bit for bit
//   independent of where the sensors are (docs/choices.md, "Sensors outside the solver"). The
//   signals hold their values of the step's start during a step, which is exact for every
//   reader: all read them through D_α or D_NO, longer than any step. Both signals then have
//   exact slopes.

#include <string>
#include <vector>

#include <Eigen/Core>

#include "contact/merkel.h"
#include "contact/pressure_field.h"
#include "contact/self_contact.h"
#include "contact/skin.h"
#include "dynamics/ode_block.h"

namespace fetalsim::dynamics {

struct SkinPart {
  std::size_t segment = 0;
  contact::SkinMesh mesh;                     ///< the physics skin: wall and self-contact forces (and the fluid's)
  std::vector<contact::TactilePoint> points;  ///< position, outward normal, region (of mesh.regions)
  /// The fluid's drag is integrated over this mesh (a coarser one of the same skin: the drag is
  /// smooth over the skin, contact is not); empty: over mesh.
  contact::SkinMesh fluid_mesh;
  const contact::SkinMesh& fluidMesh() const { return fluid_mesh.triangles.empty() ? mesh : fluid_mesh; }
  /// The self-contact's depth into this skin is measured to this mesh (its signed distance
  /// grid; a finer mesh of the same shape); empty: to mesh.
  contact::SkinMesh surface;
};

/// What the skin's measures (skin_measures.cc) look for: the hand-face contact of MODEL.md
/// §1.3 between each named hand segment and the face region of the head's skin, with the
/// pressure threshold and the least duration of an event. head < 0: no hand-face measures.
struct SkinMeasureParams {
  long head = -1;                 ///< segment index
  int face_region = -1;           ///< index into the head skin's regions
  std::vector<std::pair<std::string, std::size_t>> hands;  ///< column prefix, segment index
  double threshold = 1.0;         ///< Pa
  double event_min = 1.0;         ///< s
  double contact_rate = 100.0;    ///< Hz, default of the per-sample group "contact"
  double grid_rate = 1000.0;      ///< Hz, default of the reducers' grid
  double window = 10.0;           ///< s, default of the reducers' windows
  std::vector<std::string> segment_names;  ///< for the per-region columns
};
/// Where the Merkel and IN states are integrated (see the header comment).
enum class SensorIntegration { Solver, BetweenSteps };

struct SkinParams {
  std::string name = "skin";
  SensorIntegration sensors = SensorIntegration::Solver;
  /// BetweenSteps: a step's drive is held linear over pieces found by halving the step while
  /// some point's drive at a piece's midpoint is farther than sensor_tol from the mean of its
  /// ends, at most sensor_refine times (0: the whole step one piece, no midpoint sensed).
  double sensor_tol = 1e-3;
  int sensor_refine = 10;
  std::vector<SkinPart> parts;
  contact::WallParams wall;
  Eigen::Vector3d wall_centre = Eigen::Vector3d::Zero();  ///< ground frame
  contact::FluidParams fluid;
  contact::MerkelParams merkel;
  SkinMeasureParams measures;
  /// Self-contact between the parts' skins (off: none). `self_contact_ignore` lists segment
  /// pairs that never collide (joined by a joint, or excluded by the model file).
  bool self_contact = false;
  contact::SelfContactParams self_contact_params;
  double self_contact_grid = 0.001;    ///< SDF node spacing, m
  double self_contact_margin = 0.002;  ///< SDF box beyond each skin, m
  std::vector<std::pair<int, int>> self_contact_ignore;
};

/// The skin's per-evaluation data: wall pressure per physics face (Pa), fluid pressure per fluid
/// face (Pa), pressure per tactile point (Pa; written by sense() only where the sensors are in
/// the solver, else by the step-state sense and the touch measures), and per skin part the summed
/// spatial force of its faces (torque about the segment origin, force; ground; 6 values).
/// Self-contact, per face (zero / −1 without it): its pressure p_self (Pa), the other
/// segment's index (−1: none) and the other skin's region at the contact point (an index into
/// that skin's SkinMesh::regions; −1: none). Totals: wall_force = Σ|p_wall·A| and
/// self_force = Σ|p_self·A| over the faces (N), wall_energy and self_energy the wall's and the
/// self-contact's elastic potentials (J).
struct SkinWorkspace : BlockWorkspace {
  std::vector<double> p_wall, p_fluid, p_point, part_force, fluid_force;
  std::vector<unsigned char> wall_chunk_zero;  // PressureField::calcWall's flags
  std::vector<double> p_self;
  std::vector<int> self_other, self_other_region;
  double wall_force = 0, wall_energy = 0, self_force = 0, self_energy = 0;
  std::vector<contact::PartMotion> motion;  // per part, pointing into the kinematics
  contact::SelfContactScratch self_scratch;
  std::vector<double> held_states, held_drives;  // BetweenSteps: the cascade over a step's pieces
  // BetweenSteps: the points a sense of the step state must read (sense_all: every point; else
  // those with sense_point[k] set, in the parts with sense_part[part] set; the others' p_point
  // may be left as they were or be sensed), and per halving level the points still refined
  // there.
  bool sense_all = true;
  std::vector<unsigned char> sense_point, sense_part, held_points;
  // The points' sense: their wall pressure and the probe field's (zero) force, their
  // self-contact pressure and its broad-phase scratch.
  std::vector<double> p_point_wall, point_force, p_point_self;
  contact::SelfContactScratch tactile_scratch;
};

class SkinBlock : public OdeBlock {
 public:
  static constexpr std::size_t kStates = 3;
  /// Throws std::invalid_argument if a tactile point is attached to no face.
  explicit SkinBlock(SkinParams p);
  std::string name() const override { return p_.name; }
  /// 3 states per tactile point: not stored unless asked for (output.skin.rate).
  double stateOutputRate() const override { return 0.0; }
  std::size_t stateSize() const override { return betweenSteps() ? 0 : kStates * points_; }
  std::vector<std::string> stateNames() const override;
  /// BetweenSteps: t_prev, t_cur, then per point (x, w1, w2, drive) at t_prev, then the same at
  /// t_cur (the last accepted step).
  std::size_t stepStateSize() const override { return betweenSteps() ? 2 + 2 * kHeld * points_ : 0; }
  void initialStepState(double* z) const override;
  std::vector<std::string> stepOutputNames() const override;
  void advanceStepState(StepSense& sense, double t, double* z) const override;
  void sampleStepState(StepSense& sense, double t, const double* z, double* row) const override;
  void initialState(std::mt19937_64&, double* y0) const override;
  std::unique_ptr<BlockWorkspace> makeWorkspace() const override;
  /// The physics faces' pressures and forces and, where the sensors are in the solver, the
  /// points' pressures.
  void sense(const EvalContext& ctx, const double* y) const override;
  /// For the between-step states: only the points' pressures (p_point); the workspace's other
  /// fields are left as they were.
  void senseStepState(const EvalContext& ctx, const double* y) const override;
  bool signalsNeedSense() const override { return false; }  // Merkel and IN outputs are states
  bool signalsOnlyExport() const override { return true; }
  std::vector<std::string> signalNames() const override;
  void signals(const EvalContext& ctx, const double* y, const double* ydot, double* values,
               double* slopes) const override;
  void derivatives(const EvalContext& ctx, const double* y, double* ydot) const override;
  bool appliesForces() const override { return true; }
  void forces(const EvalContext& ctx, const double* y, ForceBuffer& out) const override;
  /// Elastic contact energy (J): the wall's ½·E_wall·δ²·A and the self-contact's ¼·E_body·δ²·A
  /// per face and direction (contact/self_contact.h), at the current kinematics.
  double potentialEnergy(const EvalContext& ctx, const double* y) const override;

  /// Measures (skin_measures.cc): "contact" (wall and self-contact force, wall contact and
  /// hand-face contact per sample), "contact_windows" (its per-window means, maxima, fractions
  /// and event counts), "touch" (pressure and Merkel output per tactile point), "touch_windows"
  /// (their per-window maximum and mean: the contact map), "touch_regions" (per segment and
  /// region with points: mean pressure, mean and largest Merkel output).
  std::vector<MeasureGroup> measureGroups() const override;
  void measure(std::size_t m, const EvalContext& ctx, const double* y, double* row) const override;
  bool measureReadsStepState(std::size_t m) const override;
  void measureStepState(std::size_t m, StepSense& sense, double t, const double* z, double* row) const override;

  std::size_t points() const { return points_; }
  void touchRow(std::size_t m, const double* p_point, const double* states, double* row) const;
  bool betweenSteps() const { return p_.sensors == SensorIntegration::BetweenSteps && points_ > 0; }
  /// Faces of the physics skin (the wall, self-contact and the measures), and of the fluid's.
  std::size_t faces() const { return field_.faces(); }
  std::size_t fluidFaces() const { return fluid_field_.faces(); }
  const SkinParams& params() const { return p_; }
  /// The self-contact bank (null without self-contact).
  const contact::SelfContact* selfContact() const { return self_.get(); }

 private:
  SkinParams p_;
  std::size_t points_ = 0, faces_ = 0;
  contact::PressureField field_;        // the physics faces: the wall
  contact::PressureField fluid_field_;  // the fluid faces: the drag
  contact::PressureField point_field_;  // the tactile points as faces of zero area
  contact::PressureFieldParams field_params_;
  // Measures: each face's part, area and region; each point's (segment, region) group.
  std::vector<std::size_t> face_part_;
  std::vector<double> face_area_;  // per face (also for the force totals)
  std::vector<int> face_region_;
  std::vector<std::size_t> part_face0_;
  std::vector<std::size_t> point_group_;
  std::vector<std::string> point_group_names_;
  void setUpMeasures();
  std::unique_ptr<contact::SelfContact> self_;
  // The points' pressures into ws.p_point: wall and fluid at each point, plus self-contact.
  void sensePoints(const EvalContext& ctx) const;

  static constexpr std::size_t kHeld = kStates + 1;  // per point between steps: x, w1, w2, drive
  std::vector<std::string> sensorStateNames() const;
  // BetweenSteps: the cascade's states at t1 from `from` (x, w1, w2, drive at t0) for the
  // drives sensed over [t0, t1], into `to`: `stride` values per point, (x, w1, w2) and, if
  // stride is kHeld, the drive at t1 (to = null: left in the workspace's held_states). Each
  // point's pieces are its own (skin_block.cc): a piece is halved again only for the points
  // that failed the test at its midpoint.
  void holdStep(StepSense& sense, const double* from, double t0, double t1, double* to, std::size_t stride) const;
  // The Merkel drives of the points from ctx's sensed pressures (of the points with points[k]
  // set; null: all).
  void drives(const EvalContext& ctx, double* s, const unsigned char* points = nullptr) const;
};

}  // namespace fetalsim::dynamics
