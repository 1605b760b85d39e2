#pragma once
// The compiled model: the multibody tree and the ODE blocks laid out in one state vector
// y = [q, u, z_block0, z_block1, ...], every signal and delayed read resolved to an index,
// and the RHS pipeline. After finalize() the engine is const: a run's mutable data lives in a
// Workspace (scratch) and in the simulation's state (t, y, delay lines).

#include <cstddef>
#include <cstdint>
#include <functional>
#include <limits>
#include <memory>
#include <random>
#include <string>
#include <utility>
#include <vector>

#include "dynamics/delay_bank.h"
#include "dynamics/forces.h"
#include "dynamics/kinematics.h"
#include "dynamics/multibody.h"
#include "dynamics/ode_block.h"

namespace fetalsim::dynamics {

/// A fixed range [offset, offset + size) of y.
struct Slice {
  std::size_t offset = 0;
  std::size_t size = 0;
};

/// A block's states whose Jacobian splits into groups of `group_size` consecutive states
/// (OdeBlock::jacobianGroupSize), coupled within an evaluation only to each other and to q, u.
struct GroupedSlice {
  Slice slice;
  std::size_t group_size = 0;
};

/// A time series the engine can sample: q, u, energy, one block's states, or one block's
/// discrete parameters (learned weights).
///
/// A plain group names each column of its rows. A matrix group instead splits each row into
/// the block's named matrices (paramMatrices()), one after another, each row-major; its rows
/// are too wide to name column by column (the fetal model's weights: 2 × 198 × 1542).
struct OutputGroupSpec {
  OutputGroupSpec() = default;
  OutputGroupSpec(std::string name_, std::vector<std::string> columns_,
                  std::vector<MatrixShape> matrices_ = {})
      : name(std::move(name_)), columns(std::move(columns_)), matrices(std::move(matrices_)) {}

  std::string name;
  std::vector<std::string> columns;   ///< plain group: one name per column
  std::vector<MatrixShape> matrices;  ///< matrix group: the row's partition (columns empty)
  double default_rate = 100.0;        ///< Hz, when a scenario does not set output.<name>.rate

  /// A window reducer: each row reduces the samples of group `source` (taken at this
  /// group's rate) over a window (its window setting, default default_window): one
  /// reduction per column. -1: not a reducer.
  long source = -1;
  std::vector<ColumnReduction> reductions;
  double default_window = 0;

  bool isMatrixGroup() const { return !matrices.empty(); }
  bool isReducer() const { return source >= 0; }
  /// Index of the plain group's column `column`. Throws std::invalid_argument naming the
  /// group and the missing column.
  std::size_t findColumn(const std::string& column) const;
  /// Values per row.
  std::size_t width() const {
    if (matrices.empty()) return columns.size();
    std::size_t w = 0;
    for (const auto& m : matrices) w += m.rows * m.cols;
    return w;
  }
};

/// A named point fixed on a segment, sampled in the output group "sites": position, velocity
/// and acceleration in ground.
struct Site {
  static constexpr std::size_t kGround = static_cast<std::size_t>(-1);
  std::string name;
  std::size_t segment = 0;  ///< kGround: a fixed point of ground (velocity and acceleration 0)
  Eigen::Vector3d p_B = Eigen::Vector3d::Zero();  ///< in the segment frame
};

/// Scratch buffers of one RHS evaluation, sized at build time; nothing in the RHS allocates.
/// The integrator's interpolant within its last step: the state at t into y.
using Interpolant = std::function<void(double t, double* y)>;

struct Workspace {
  std::unique_ptr<Multibody::Scratch, void (*)(Multibody::Scratch*)> mb{nullptr, nullptr};
  /// The evaluations made with this workspace are Jacobian columns (EvalContext::jacobian_column).
  bool jacobian_column = false;
  /// The time, history and history version the delayed reads in `delayed` were taken at (the
  /// iterations and Jacobian columns of a step share t_n: their reads are taken once).
  double delayed_t = std::numeric_limits<double>::quiet_NaN();
  const DelayBank* delayed_bank = nullptr;
  std::uint64_t delayed_version = 0;
  BodyKinematics kinematics;
  std::vector<double> signals_now;
  std::vector<double> signal_slopes;
  std::vector<double> delayed;  // all blocks' reads, block after block
  std::vector<HermiteWeights> delay_weights;  // one per distinct non-zero delay
  ForceBuffer gravity, limits, springs, total;
  std::vector<ForceBuffer> block_forces;  // one per block that applies forces
  std::vector<double> ydot;  // for sampling and slopes
  std::vector<double> scratch;  // every block's scratch, block after block
  std::vector<std::unique_ptr<BlockWorkspace>> blocks;  // each block's typed workspace (or null)
  std::vector<double> sample_ydot;  // sampling the sites: a full evaluation's ẏ
  std::vector<double> accelerations;  // 6 per segment
  std::vector<double> y_step;  // a state inside the last step (between-step states' sensing)
  std::vector<double> recorded_in, recorded_in_slopes;  // a block's recorded signals' inputs
  std::vector<double> update_inputs;  // a block's update inputs
  std::vector<std::uint64_t> params_epoch;  // per block: EvalContext::params_epoch
};

class Engine {
 public:
  /// `body` may be null for models without mechanics (pure delay equations).
  explicit Engine(std::unique_ptr<Multibody> body);
  ~Engine();

  /// Sites to sample as the output group "sites" (before finalize()).
  void setSites(std::vector<Site> sites);
  const std::vector<Site>& sites() const { return sites_; }

  /// Register a block (before finalize()); returns its index.
  std::size_t addBlock(std::unique_ptr<OdeBlock> block);
  /// Lay out y, resolve signals and delayed reads. Throws std::invalid_argument naming an
  /// unknown signal or a negative delay.
  void finalize();

  // --- layout --------------------------------------------------------------------------------
  std::size_t stateSize() const { return n_; }
  bool hasMultibody() const { return body_ != nullptr; }
  const Multibody& multibody() const { return *body_; }
  Slice qSlice() const { return {0, nq_}; }
  Slice uSlice() const { return {nq_, nu_}; }
  std::size_t numBlocks() const { return blocks_.size(); }
  const OdeBlock& block(std::size_t i) const { return *blocks_[i]; }
  Slice blockSlice(std::size_t i) const { return block_slices_[i]; }
  /// The name of every integrator state component, in state order: "q:<coordinate>",
  /// "u:<speed>", "<block>:<state>" (for messages and diagnostics; built on each call).
  std::vector<std::string> stateComponentNames() const;
  std::size_t numSignals() const { return signal_names_.size(); }
  const std::vector<std::string>& signalNames() const { return signal_names_; }
  std::size_t numDelayedSignals() const { return bank_columns_; }
  /// Distinct non-zero delays read, ascending.
  const std::vector<double>& delays() const { return delays_; }
  double minDelay() const { return delays_.empty() ? 0.0 : delays_.front(); }
  double maxDelay() const { return delays_.empty() ? 0.0 : delays_.back(); }
  /// The blocks whose states have a declared Jacobian group structure, in state order: each
  /// block whose jacobianGroupSize() divides its size and which reads no block's signal
  /// without a delay (such a read couples it at once to that block's states). For Newton's
  /// structured linear solve; the states of other blocks are in none.
  std::vector<GroupedSlice> jacobianGroups() const;

  // --- run data --------------------------------------------------------------------------------
  Workspace makeWorkspace() const;
  DelayBank makeDelayBank(double expected_step) const;
  void initialState(std::mt19937_64& rng, double* y0) const;
  /// Every state's typical magnitude (OdeBlock::stateScales; q and u: Multibody's).
  std::vector<double> stateScales() const;

  /// Discrete data (between-step parameters such as learned weights, the updates' own state,
  /// and the blocks' between-step states): size and initial values.
  std::size_t discreteSize() const { return discrete_size_; }
  void initialDiscrete(std::mt19937_64& rng, double* d) const;
  /// Smallest non-zero update interval of the blocks (0: no updates), and each block's.
  const std::vector<double>& updateIntervals() const { return update_intervals_; }

  /// The right-hand side ẏ = f(t, y) with delayed signals from `history` and the discrete
  /// parameters `d`. Pure: reads the engine, the history and d, writes only `ws` and `ydot`.
  /// Stages in fixed order (DESIGN.md).
  void evaluate(double t, const double* y, const DelayBank& history, const double* d, Workspace& ws,
                double* ydot) const;

  /// The delayed signals' values and slopes at (t, y, ydot), in delay-bank column order: what
  /// the delay lines record after an accepted step (NaN slope: estimate from history).
  void delayedSignals(double t, const double* y, const double* ydot, const DelayBank& history,
                      const double* d, Workspace& ws, double* values, double* slopes) const;

  /// After an accepted step ending at (t, y, ydot): advance the blocks' between-step states
  /// (OdeBlock::stepStateSize) in d to t, sensing inside the step at states from `interp`
  /// (null: only at t itself, as at the start), then give the delayed signals' values and
  /// slopes as delayedSignals() does (from the advanced states); values null: only the advance.
  /// Without such states it is delayedSignals(). Called again at the same t it changes nothing.
  void acceptStep(double t, const double* y, const double* ydot, const DelayBank& history, double* d,
                  Workspace& ws, double* values, double* slopes, const Interpolant* interp) const;
  /// Whether some block has recorded signals (OdeBlock::recordedSignalNames): the delay lines
  /// then record again after a discrete update, at the same time, since the recorded signals
  /// may depend on the parameters that changed (a jump in the history).
  bool hasRecordedSignals() const { return !recorded_blocks_.empty(); }
  /// Whether some block has between-step states.
  bool hasStepStates() const { return !step_blocks_.empty(); }
  /// Block i's between-step states in d.
  Slice stepStateSlice(std::size_t i) const { return block_step_state_[i]; }

  /// Run the discrete updates due at time t (interval divides t): an RHS evaluation at (t, y)
  /// gives their context. `which[i]` says whether block i's update is due.
  void update(double t, const double* y, const DelayBank& history, double* d, Workspace& ws,
              const std::vector<bool>& which) const;
  /// Tell ws that every block's parameters in d may have changed (d set afresh: a start, a
  /// restore, a caller's own edit), so that what blocks derived from them is derived again.
  /// update() does this itself for the blocks it updates, in its own ws.
  void paramsChanged(Workspace& ws) const;
  /// The context block i sees in an evaluation with workspace ws (for benchmarks and tests
  /// that call a block's stages one at a time, after prepare-like setup).
  EvalContext context(std::size_t block, double t, const double* d, Workspace& ws) const;
  /// Block i's parameter slice in d.
  Slice paramSlice(std::size_t i) const { return block_params_[i]; }

  // --- outputs ---------------------------------------------------------------------------------
  const std::vector<OutputGroupSpec>& outputGroups() const { return groups_; }
  /// Index of the output group `name` ("q", "energy", "sites", a block's name, or
  /// "<block>_params"). Throws std::invalid_argument naming the missing group and the groups
  /// there are. A lookup by name, for setting up (not for the hot path).
  std::size_t findGroup(const std::string& name) const;
  /// One row of output group g at (t, y) with discrete data d (the sites group evaluates the
  /// right-hand side, reading delayed signals from `history`; a block's between-step states
  /// may sense inside the last step, at states from `interp`). A reducer's row is one sample
  /// of its source group.
  void sample(std::size_t g, double t, const double* y, const DelayBank& history, const double* d, Workspace& ws,
              double* row, const Interpolant* interp = nullptr) const;
  /// What sampling group g needs of an evaluation at the sample time, in increasing order:
  /// nothing (copies of y or d), the kinematics (stages 1, 3), stages 1-6 (the blocks'
  /// sense: measures), a full evaluation (the sites' accelerations).
  enum class SampleNeeds { Nothing = 0, Kinematics = 1, Sense = 2, Evaluation = 3 };
  SampleNeeds sampleNeeds(std::size_t g) const;
  /// Whether sampling group g senses at other states than the sample's (a block's between-step
  /// states, sensed inside the last step): it overwrites ws, so it comes after the other groups
  /// due at the same time.
  bool sampleSensesElsewhere(std::size_t g) const;
  /// Whether group g is a measure (or a reducer of one) whose row an RHS evaluation's sense
  /// gives (MeasureGroup::from_evaluation): sampleFrom() on the workspace of that evaluation,
  /// without preparing a sample.
  bool measureFromEvaluation(std::size_t g) const;
  /// Whether group g is a measure (or a reducer of one) of a block's between-step states
  /// (OdeBlock::measureReadsStepState): it senses inside the last step by itself.
  bool measureReadsStepState(std::size_t g) const;
  /// The segments' accelerations of a sample from u̇ (the integrator's interpolated
  /// derivative) instead of a full evaluation: after prepareSample(Kinematics or Sense) on
  /// ws, the sites group's rows read them. ydot: the whole state's derivative.
  void sampleAccelerations(const double* ydot, Workspace& ws) const;
  /// Prepare ws at (t, y) to `level`; then sampleFrom() gives the row of every group that
  /// needs at most that level, without evaluating again (several groups due at one time).
  void prepareSample(SampleNeeds level, double t, const double* y, const DelayBank& history, const double* d,
                     Workspace& ws) const;
  /// `history`: the delay lines, for a block that reads delayed signals while it integrates its
  /// between-step states (null: such a block then reads the delayed values last prepared).
  void sampleFrom(std::size_t g, double t, const double* y, const double* d, Workspace& ws, double* row,
                  const Interpolant* interp = nullptr, const DelayBank* history = nullptr) const;

  /// Renormalise quaternions in y (at checkpoints and restarts).
  void normalize(double* y) const;

 private:
  struct Read {
    std::size_t signal;      // index into signals_now
    std::size_t column;      // delay-bank column (if delay > 0)
    std::size_t delay_index; // into delays_ (if delay > 0)
    bool immediate;          // delay == 0
  };
  // Block i's delayed reads (delay > 0) at t, into ws.delayed (a between-step state's drive).
  void readDelayed(std::size_t i, double t, const DelayBank& history, Workspace& ws) const;
  // Stages 1-6b: kinematics, sense, delayed reads, current signals (with slopes if ydot).
  void prepare(double t, const double* y, const double* ydot, const DelayBank& history, const double* d,
               Workspace& ws, bool with_slopes, bool signals_only = false) const;
  // Stages 1-5 (kinematics, sense; for the signals alone only the blocks whose signals read
  // their sense) and 6a-6c (delayed reads, signals).
  void prepareSense(double t, const double* y, const double* d, Workspace& ws, bool signals_only) const;
  // rhs: for an RHS evaluation (the blocks of rhs_skips_signals_ are not asked for signals).
  void prepareSignals(double t, const double* y, const double* ydot, const DelayBank& history, const double* d,
                      Workspace& ws, bool with_slopes, bool rhs = false) const;
  // Stages 1-5 for block i alone at (t, y) (kinematics, its sense): for its between-step states.
  void senseBlock(std::size_t i, double t, const double* y, const double* d, Workspace& ws) const;
  class BlockStepSense;

  std::unique_ptr<Multibody> body_;
  std::vector<std::unique_ptr<OdeBlock>> blocks_;
  bool finalized_ = false;
  std::size_t nq_ = 0, nu_ = 0, n_ = 0;
  std::vector<Slice> block_slices_;
  std::vector<std::string> signal_names_;
  std::vector<std::size_t> block_signal_offset_;  // first signal of each block
  std::size_t recorded_first_ = 0;                // signals from here on are recorded signals
  std::vector<std::size_t> block_recorded_offset_;  // first recorded signal of each block
  std::vector<std::size_t> recorded_blocks_;        // blocks with recorded signals
  std::vector<std::vector<std::size_t>> recorded_inputs_, update_inputs_;  // per block: signals
  std::size_t mb_signals_ = 0;                    // q and u signals of the multibody
  std::vector<long> signal_column_;               // signal -> bank column, -1 if not delayed
  std::vector<std::size_t> column_signal_;        // bank column -> signal
  std::size_t bank_columns_ = 0;
  std::vector<double> delays_;
  std::vector<Read> reads_;                 // all blocks, block after block
  std::vector<std::size_t> block_read_offset_;
  std::vector<std::size_t> force_block_;    // blocks that apply forces
  std::vector<OutputGroupSpec> groups_;
  enum class GroupKind { Q, U, Energy, Sites, Poses, BlockState, BlockParams, Measure };
  struct GroupSource {
    GroupKind kind;
    std::size_t block = 0;    // BlockState, BlockParams, Measure
    std::size_t measure = 0;  // Measure: index in the block's measureGroups()
    bool from_evaluation = false;  // Measure: MeasureGroup::from_evaluation of the measure
  };
  std::vector<GroupSource> group_source_;  // per group (a reducer: its source's)
  std::vector<Site> sites_;
  long sites_group_ = -1;
  std::size_t first_block_group_ = 0;
  std::vector<std::size_t> param_group_block_;  // groups after the block groups: their block
  std::vector<Slice> block_scratch_;
  std::vector<bool> block_senses_;  // has scratch or a typed workspace: its sense() runs
  // signals() only exports and no read of its signals is immediate: an RHS evaluation skips it
  std::vector<bool> rhs_skips_signals_;
  std::size_t scratch_size_ = 0;
  std::vector<Slice> block_params_, block_update_state_, block_step_state_;
  std::vector<std::size_t> step_blocks_;  // blocks with between-step states
  std::size_t discrete_size_ = 0;
  std::vector<double> update_intervals_;  // per block
};

}  // namespace fetalsim::dynamics
