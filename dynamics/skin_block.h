#pragma once
// Skin and touch as one ODE block (MODEL.md §2-3), the adapter of contact::PressureField and
// contact::TactileSampling: per RHS evaluation each skin face gets a pressure from the uterine
// wall and the amniotic fluid and its force −p·A·n (the field, in contact/); each tactile point
// reads the pressure of the face it lies on and drives its Merkel cell (1 state) and tactile
// interneuron (the spinal-neuron filter, 2 states). The physics does not depend on where the
// sensors are: forces come from every face, sensors only sample. This block maps the segments'
// kinematics onto the field and its 3 states per point onto the Merkel and IN kernels.
//
// Exports merkel_k (exact slope) and in_k (biproper; slope estimated by the delay line).
// Self-contact (FCL) joins this block for the fetal model.

#include <string>
#include <vector>

#include <Eigen/Core>

#include "contact/merkel.h"
#include "contact/pressure_field.h"
#include "contact/skin.h"
#include "contact/tactile_sampling.h"
#include "dynamics/ode_block.h"

namespace fetalsim::dynamics {

struct SkinPart {
  std::size_t segment = 0;
  contact::SkinMesh mesh;
  std::vector<contact::TactilePoint> points;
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

struct SkinParams {
  std::string name = "skin";
  std::vector<SkinPart> parts;
  contact::WallParams wall;
  Eigen::Vector3d wall_centre = Eigen::Vector3d::Zero();  ///< ground frame
  contact::FluidParams fluid;
  contact::MerkelParams merkel;
  SkinMeasureParams measures;
};

/// The skin's per-evaluation data: pressure per face (Pa), wall pressure per face (Pa),
/// pressure per tactile point (Pa), and per skin part the summed spatial force of its faces
/// (torque about the segment origin, force; ground; 6 values).
struct SkinWorkspace : BlockWorkspace {
  std::vector<double> p_face, p_wall, p_point, part_force;
  // Self-contact (filled by the self-contact stage): per face its pressure (Pa), the other
  // segment's index (-1: none) and the other skin's region index at the contact point; and
  // the evaluation's totals (N).
  std::vector<double> p_self;
  std::vector<int> self_other, self_other_region;
  double wall_force = 0, self_force = 0;
};

class SkinBlock : public OdeBlock {
 public:
  static constexpr std::size_t kStates = 3;
  /// Throws std::invalid_argument if a tactile point is attached to no face.
  explicit SkinBlock(SkinParams p);
  std::string name() const override { return p_.name; }
  /// 3 states per tactile point: not stored unless asked for (output.skin.rate).
  double stateOutputRate() const override { return 0.0; }
  std::size_t stateSize() const override { return kStates * points_; }
  std::vector<std::string> stateNames() const override;
  void initialState(std::mt19937_64&, double* y0) const override;
  std::unique_ptr<BlockWorkspace> makeWorkspace() const override;
  void sense(const EvalContext& ctx, const double* y) const override;
  bool signalsNeedSense() const override { return false; }  // Merkel and IN outputs are states
  std::vector<std::string> signalNames() const override;
  void signals(const EvalContext& ctx, const double* y, const double* ydot, double* values,
               double* slopes) const override;
  void derivatives(const EvalContext& ctx, const double* y, double* ydot) const override;
  bool appliesForces() const override { return true; }
  void forces(const EvalContext& ctx, const double* y, ForceBuffer& out) const override;

  /// Measures (skin_measures.cc): "contact" (wall and self-contact force, wall contact and
  /// hand-face contact per sample), "contact_windows" (its per-window means, maxima, fractions
  /// and event counts), "touch" (pressure and Merkel output per tactile point), "touch_windows"
  /// (their per-window maximum and mean: the contact map), "touch_regions" (per segment and
  /// region with points: mean pressure, mean and largest Merkel output).
  std::vector<MeasureGroup> measureGroups() const override;
  void measure(std::size_t m, const EvalContext& ctx, const double* y, double* row) const override;

  std::size_t points() const { return points_; }
  std::size_t faces() const { return field_.faces(); }
  const SkinParams& params() const { return p_; }

 private:
  SkinParams p_;
  std::size_t points_ = 0, faces_ = 0;
  contact::PressureField field_;
  contact::TactileSampling sampling_;
  contact::PressureFieldParams field_params_;
  // Measures: each face's part, area and region; each point's (segment, region) group.
  std::vector<std::size_t> face_part_;
  std::vector<double> face_area_;
  std::vector<int> face_region_;
  std::vector<std::size_t> part_face0_;
  std::vector<std::size_t> point_group_;
  std::vector<std::string> point_group_names_;
  void setUpMeasures();
};

}  // namespace fetalsim::dynamics
