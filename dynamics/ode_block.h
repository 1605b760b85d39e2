#pragma once
// An ODE block: a group of continuous states with a pure derivative function. Each block
// declares its size, the signals it exports (for other blocks to read, at once or delayed)
// and the delayed signals it reads, once, when the model is built; the engine gives it a fixed
// slice of y and resolves its reads to delay-line columns. Adding a kind of block means writing
// one subclass and registering it with Engine::addBlock.
//
// During an RHS evaluation a block sees an EvalContext: the time, its own slice of y, the
// current value of every signal, its delayed reads (in declaration order) and the segments'
// kinematics. It must not keep state between evaluations: CVODE evaluates trial points that it
// may reject.

#include <cstddef>
#include <cstdint>
#include <memory>
#include <random>
#include <string>
#include <utility>
#include <vector>

#include "dynamics/forces.h"
#include "dynamics/kinematics.h"

namespace fetalsim::dynamics {

/// A signal read at t - delay (delay >= 0, seconds). Signal names are "block.signal".
struct DelayedRead {
  std::string signal;
  double delay = 0;
};

/// A named rows × cols matrix within a block's parameters, stored row-major. Labels are
/// optional (empty: none) and meant for short axes only.
struct MatrixShape {
  std::string name;
  std::size_t rows = 0, cols = 0;
  std::vector<std::string> row_labels, col_labels;
};

/// A block's typed per-evaluation data (pressures, forces, contact lists, ...): made once per
/// engine workspace by OdeBlock::makeWorkspace() with every buffer sized at build time, written
/// by the block's sense() and read by its later stages. Nothing in it outlives an evaluation's
/// meaning: it is scratch, not state (checkpoints do not save it).
/// How a window reducer combines one column of its source group's samples over a window.
struct ColumnReduction {
  enum class Op { Mean, Max, Events, Jerk };
  Op op = Op::Mean;
  std::size_t column = 0;   ///< the source group's column
  /// Events: count runs of consecutive samples with the column > 0.5 that last longer than
  /// this (n samples last n / rate seconds), each once, in the window where it passes it.
  /// Jerk: the mean over the window of ‖a_k − a_(k−1)‖·rate, a = the three columns from
  /// `column` (a site's acceleration) at consecutive grid samples (the jerk index, MODEL.md
  /// §1.3).
  double min_duration = 0;
};

/// An output group a block computes from its sense() stage (a measure: not states), or a
/// window reducer of such a group. Plain groups only (one name per column).
struct MeasureGroup {
  MeasureGroup() = default;
  MeasureGroup(std::string name_, std::vector<std::string> columns_, double rate)
      : name(std::move(name_)), columns(std::move(columns_)), default_rate(rate) {}
  std::string name;
  std::vector<std::string> columns;
  double default_rate = 0;  ///< Hz (a reducer: the rate of the grid it reduces)
  /// A reducer: the index (in the block's measureGroups()) of the measure it reduces, one
  /// reduction per column, and the default window (s, > 0). -1: a measure.
  long source = -1;
  std::vector<ColumnReduction> reductions;
  double default_window = 0;
  /// A measure whose row reads only what every RHS evaluation's sense computes (not what
  /// the block senses between steps): the run may take it from the integrator's own
  /// evaluations at the accepted steps (Simulation, output.measures_from) instead of sensing
  /// again at each sample.
  bool from_evaluation = false;
};

struct BlockWorkspace {
  virtual ~BlockWorkspace() = default;
};

struct EvalContext {
  double t = 0;
  const double* signals_now = nullptr;  ///< every signal at t, engine order (from stage 6b on)
  const double* delayed = nullptr;      ///< this block's reads, declaration order
  const BodyKinematics* kinematics = nullptr;
  double* scratch = nullptr;            ///< this block's scratch: written by sense(), read after
  BlockWorkspace* workspace = nullptr;  ///< this block's typed workspace (null if it has none)
  const double* params = nullptr;       ///< this block's discrete parameters (e.g. learned weights)
  /// Changes whenever `params` may have changed (Engine::update, Engine::paramsChanged): a
  /// block may keep what it derives from its parameters in its workspace while this and the
  /// params pointer stay the same.
  std::uint64_t params_epoch = 0;
  const double* step_state = nullptr;   ///< this block's between-step states (null if it has none)
  /// In update() only: the current values of the block's updateInputs(), in declaration order.
  const double* update_inputs = nullptr;
  /// A column of Newton's difference-quotient Jacobian (an evaluation a step away from the last
  /// ordinary one, at y + ε·e_c with ε about 1.5e-8·|y_c|): a block may linearise what is
  /// costly about that evaluation, since only the Jacobian reads it (never the solution).
  bool jacobian_column = false;
};

/// ctx.workspace as the block's own type W (the one its makeWorkspace() returned).
template <class W>
W& workspaceOf(const EvalContext& ctx) {
  return static_cast<W&>(*ctx.workspace);
}

/// What a block that advances between-step states may ask for (OdeBlock::advanceStepState):
/// the context of an evaluation at a time t within the last accepted step, up to the block's
/// senseStepState() (by default its whole sense()), with the state from the integrator's interpolant (exactly the accepted state at
/// the step's end). Each call overwrites the workspace the previous one returned.
class StepSense {
 public:
  virtual ~StepSense() = default;
  virtual const EvalContext& at(double t) = 0;
  /// The block's delayed reads at t (ctx.delayed) without a sense: the rest of the context is
  /// that of the last at(). By default a whole at(t).
  virtual const EvalContext& readsAt(double t) { return at(t); }
};

class OdeBlock {
 public:
  virtual ~OdeBlock() = default;
  virtual std::string name() const = 0;
  virtual std::size_t stateSize() const = 0;
  virtual std::vector<std::string> stateNames() const = 0;
  /// Initial values of the block's states; random draws come from the run's generator.
  virtual void initialState(std::mt19937_64& rng, double* y0) const = 0;
  /// Each state's typical magnitude in its own unit (what "small" means for it): with
  /// solver.atol_scale > 0 the solver's absolute tolerance for the state is atol_scale times
  /// this (docs/integrators.md). Default 1 for every state.
  virtual void stateScales(double* scale) const {
    for (std::size_t i = 0; i < stateSize(); ++i) scale[i] = 1.0;
  }

  /// The block's Jacobian structure (Newton's structured linear solve, docs/integrators.md):
  /// a size g > 0 declares that within one RHS evaluation (not through delayed reads) each
  /// state's derivative depends only on the states of its own group of g consecutive states
  /// (the block's states split into stateSize()/g such groups) and on q and u. 0 (the
  /// default): nothing declared (the structured solve takes the block's Jacobian as 0).
  virtual std::size_t jacobianGroupSize() const { return 0; }

  /// Scratch doubles the block needs per evaluation (filled by sense()).
  virtual std::size_t scratchSize() const { return 0; }
  /// The block's typed workspace, sized for the model (default: none). The engine makes one
  /// per Workspace and hands it to every stage as ctx.workspace; the block casts it back to
  /// its own type (workspaceOf()).
  virtual std::unique_ptr<BlockWorkspace> makeWorkspace() const { return nullptr; }
  /// Stages 2-5: what the block derives from the body's kinematics (muscle path lengths and
  /// rates, the skin's pressure field, tactile samples), into ctx.scratch or ctx.workspace.
  /// Called only for blocks with scratch or a workspace.
  virtual void sense(const EvalContext& ctx, const double* y) const {}
  /// Whether signals() reads what sense() wrote (if not, recording the delay lines after a
  /// step skips this block's sense stage).
  virtual bool signalsNeedSense() const { return true; }
  /// Whether signals() writes the exported values and slopes alone (no scratch, nothing the
  /// derivatives read): then an RHS evaluation skips it when no block reads one of its signals
  /// without a delay (the delayed reads come from the history, recorded with signals() after
  /// each step).
  virtual bool signalsOnlyExport() const { return false; }

  /// Names of the exported signals (without the block prefix).
  virtual std::vector<std::string> signalNames() const { return {}; }
  /// Stage 6b: values of the exported signals and, if ydot is not null, their time derivatives
  /// (for the delay lines' Hermite slopes). A slope the block cannot give exactly may be left
  /// NaN: the delay line then estimates it from the previous samples. ctx.delayed holds the
  /// block's delayed reads (non-zero delays only at this point) and ctx.scratch its sense().
  virtual void signals(const EvalContext& ctx, const double* y, const double* ydot, double* values,
                       double* slopes) const {}
  virtual std::vector<DelayedRead> delayedReads() const { return {}; }

  /// Recorded signals: exported signals computed only when the delay lines record an
  /// accepted step (and again after a discrete update at a stop, where the parameters they
  /// depend on may jump), never inside the RHS; so they can be read only through a delay. A
  /// block uses them for a delayed quantity that is costly to form from many delayed signals
  /// in every evaluation (the tactile drive W·x: one sum per step instead of one per RHS,
  /// over the 2 × K delayed tactile columns it replaces). Names without the block prefix.
  virtual std::vector<std::string> recordedSignalNames() const { return {}; }
  /// The signals ("block.signal") the recorded signals are formed from, read at the recorded
  /// time itself (between-step states' signals included: at a recording they are current).
  virtual std::vector<std::string> recordedInputs() const { return {}; }
  /// The recorded signals' values and slopes from the inputs' values and slopes (a slope
  /// left NaN is estimated by the delay line), with ctx.params (the block's parameters now).
  virtual void recordedSignals(const EvalContext& ctx, const double* in_values, const double* in_slopes,
                               double* values, double* slopes) const {}

  /// Stage 6d: the block's derivatives.
  virtual void derivatives(const EvalContext& ctx, const double* y, double* ydot) const = 0;
  /// Stage 7: forces the block applies to the body (into its own buffer), if any.
  virtual bool appliesForces() const { return false; }
  virtual void forces(const EvalContext& ctx, const double* y, ForceBuffer& out) const {}
  /// The potential energy of the block's forces at the current kinematics (J), for the energy
  /// output's "contact" column (0: none or not conservative). May call the block's sense().
  virtual double potentialEnergy(const EvalContext& ctx, const double* y) const { return 0.0; }

  // --- discrete updates between steps (learning) ---------------------------------------------
  /// Parameters read by the RHS (ctx.params) and changed only between steps, and the update's
  /// own state (running means); both are part of the run's state and of checkpoints.
  virtual std::size_t paramSize() const { return 0; }
  virtual std::size_t updateStateSize() const { return 0; }
  virtual void initialParams(std::mt19937_64& rng, double* params, double* update_state) const {}
  /// How the parameters split into named matrices, in storage order; their sizes sum to
  /// paramSize(). Empty (the default): one 1 × paramSize() matrix named "params". The output
  /// group "<block>_params" stores one dataset per matrix.
  virtual std::vector<MatrixShape> paramMatrices() const { return {}; }

  // --- the block's output groups: its states (group <name>) and, if it has parameters, those
  // (group <name>_params), each sampled at the rate the block declares here unless a scenario
  // sets output.<group>.rate.
  virtual double stateOutputRate() const { return 10.0; }  ///< Hz
  /// Measures: output groups computed, at their sample times, from an evaluation's stages
  /// 1-6 (the block's sense() has run on ctx.workspace); and window reducers of them.
  virtual std::vector<MeasureGroup> measureGroups() const { return {}; }
  /// One row of measure m (an index into measureGroups(), not a reducer).
  virtual void measure(std::size_t m, const EvalContext& ctx, const double* y, double* row) const {}
  virtual double paramOutputRate() const { return 0.01; }  ///< Hz
  /// Seconds between updates (0: none). The update runs at t = k·interval with the context of
  /// an RHS evaluation's stages 1-6 at (t, y), the signals' (a block whose signals do not read
  /// its sense, signalsNeedSense(), is not sensed), and may change the parameters and its own
  /// state.
  virtual double updateInterval() const { return 0.0; }
  virtual void update(const EvalContext& ctx, const double* y, double* params, double* update_state) const {}
  /// Signals ("block.signal") update() reads at the update time itself (ctx.update_inputs):
  /// an update runs at a stop, where every signal, a between-step state's included, is
  /// current. A block that needs such a signal's past keeps it in its update state.
  virtual std::vector<std::string> updateInputs() const { return {}; }

  // --- states integrated by the block itself, between accepted steps ------------------------
  // Continuous states kept out of CVODE's vector (so out of its error test, norms and linear
  // algebra): the block advances them after every accepted step, from the step's start to its
  // end, by a rule of its own (the skin's Merkel cells and tactile interneurons: the exact
  // solution of their linear filters for a drive linear over the step). Only states whose
  // signals reach the rest of the model through delays longer than the largest step may live
  // here: during a step their signals hold the values of its start, and the engine refuses a
  // zero-delay read of them. They are part of the run's discrete data (checkpoints save them).
  /// Doubles of between-step data (0: none).
  virtual std::size_t stepStateSize() const { return 0; }
  virtual void initialStepState(double* z) const {}
  /// Columns the block's output group has after its CVODE states (from sampleStepState()).
  virtual std::vector<std::string> stepOutputNames() const { return {}; }
  /// After an accepted step ending at t: advance z to t, sensing where it needs to within the
  /// step (`sense`). Called again at the same t it changes nothing.
  virtual void advanceStepState(StepSense& sense, double t, double* z) const {}
  /// What StepSense::at() runs after the kinematics: the part of sense() that advanceStepState
  /// and sampleStepState read (default: all of it).
  virtual void senseStepState(const EvalContext& ctx, const double* y) const { sense(ctx, y); }
  /// The sampled values (stepOutputNames()) at t within the last accepted step, from z (as
  /// advanced to the step's end) and `sense`; at the step's end they equal the advanced states.
  virtual void sampleStepState(StepSense& sense, double t, const double* z, double* row) const {}
  /// Whether measure m reads the between-step states; the engine then samples it by
  /// measureStepState() at t within the last accepted step (sensing there as sampleStepState
  /// does) instead of measure().
  virtual bool measureReadsStepState(std::size_t m) const { return false; }
  virtual void measureStepState(std::size_t m, StepSense& sense, double t, const double* z, double* row) const {}
};

}  // namespace fetalsim::dynamics
