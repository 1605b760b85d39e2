#pragma once
// A run of a compiled model: its mutable state (t, y, delay lines, the random generator, the
// output samplers) and the loop that advances it with the integrator solver.method names
// (integrator.h: CVODE, Simbody's RK-Merson and CPodes, semi-implicit Euler).
//
// The loop takes one integrator step at a time, never past the next stop (the end, a
// checkpoint, a delay breakpoint). After every accepted step it records the delayed signals
// (value and slope) and takes the output samples that fall in the step from the integrator's
// interpolant. At a stop it restarts the integrator (Integrator::reinit) from the state
// reached: this is what makes a run resumed from a checkpoint identical, bit for bit, to one
// that never stopped.
//
// Breakpoints: where a delayed signal's history joins the solution (t0) its derivative jumps,
// and the jump reappears at t0 + k·D, one derivative higher each time. The loop stops and
// restarts at t0 + k·D for k = 1..breakpoint_order and every delay D, so no step straddles a
// low-order discontinuity.

#include <cstdint>
#include <functional>
#include <limits>
#include <memory>
#include <random>
#include <string>
#include <vector>

#include "dynamics/cvode_driver.h"
#include "dynamics/integrator.h"
#include "dynamics/delay_bank.h"
#include "dynamics/engine.h"

namespace fetalsim::dynamics {

/// How often a group is sampled. rate = 0 turns the group off. window > 0 replaces the raw
/// samples by per-window means of the samples (one row per window); a reducer group
/// (OutputGroupSpec::isReducer) reduces its source's samples, taken at its rate, over windows
/// of `window` seconds as its reductions say.
inline SolverStats operator+(SolverStats a, const SolverStats& b) { return a += b; }

struct GroupSampling {
  double rate = 0;    ///< Hz
  double window = 0;  ///< s
};

struct RunSettings {
  double duration = 1.0;
  SolverOptions solver;
  double checkpoint_interval = 0;  ///< s; 0: only at the end
  int breakpoint_order = 3;
  /// Shortest time between two samples of the delay lines (0: every accepted step). A step
  /// that ends closer to the last sample is not recorded, except at a stop.
  double history_step = 0;  // (scenarios default to 1e-4 s: solver.history_step)
  std::vector<GroupSampling> sampling;  ///< one per engine output group
  /// Testing aid: after writing this checkpoint (1-based), run on for half an interval and
  /// end the process at once, without flushing, as a kill would.
  long abort_after_checkpoint = 0;
  /// Restart the integrator after each discrete update (learning), or let its error control
  /// absorb the small jump in the RHS.
  bool reinit_after_update = false;
  /// Samples from the integrator's own work where it allows (output.measures_from = "steps"):
  /// the measures that every RHS evaluation computes (Engine::measureFromEvaluation) from the
  /// corrector's last evaluation at each accepted step, linear between the steps' ends, and
  /// the sites' accelerations from the interpolant's derivative. false ("samples"): a fresh
  /// sense or RHS evaluation at every sample time.
  bool measures_from_steps = true;
};

/// Where samples go (the HDF5 writer in scenarios/ implements it).
class OutputSink {
 public:
  virtual ~OutputSink() = default;
  virtual void append(std::size_t group, double t, const double* row) = 0;
  /// Make everything appended so far durable, with the solver statistics at time t.
  virtual void flush(double t, const SolverStats& stats) = 0;
  /// Rows durable per group (after the last flush).
  virtual std::vector<std::uint64_t> rows() const = 0;
  /// Cut every group back to `rows` (resuming from a checkpoint).
  virtual void truncate(const std::vector<std::uint64_t>& rows) = 0;
};

/// Progress after a step: simulated time reached, end time.
using ProgressFn = std::function<void(double t, double t_end)>;
/// Called with a checkpoint's path after it is written.
using CheckpointFn = std::function<void(const std::string& path)>;

class Simulation {
 public:
  Simulation(const Engine& engine, const RunSettings& settings, std::uint64_t seed);

  /// Fresh start at t = 0 from the model's initial state.
  void start();
  /// Continue from a checkpoint payload (see checkpoint()). Settings may extend the duration.
  void restore(const std::string& payload, OutputSink& sink);
  /// Opaque text stored at the head of every checkpoint (the run folder stores what the run
  /// was built from, so that `resume` can refuse changed inputs).
  void setCheckpointTag(std::string tag) { checkpoint_tag_ = std::move(tag); }
  /// A checkpoint payload's tag and time, without restoring it.
  struct CheckpointHead {
    std::string tag;
    double t = 0;
  };
  static CheckpointHead peek(const std::string& payload);
  /// The run's full state as bytes.
  std::string checkpoint(const OutputSink& sink) const;
  /// The same bytes, into a stream (a checkpoint file, without the payload whole in memory).
  void writeCheckpointPayload(std::ostream& os, const OutputSink& sink) const;

  /// Advance to settings.duration, writing checkpoints into `checkpoint_dir` (if not empty).
  void run(OutputSink& sink, const std::string& checkpoint_dir, const ProgressFn& progress = {},
           const CheckpointFn& on_checkpoint = {});

  double t() const { return t_; }
  const std::vector<double>& y() const { return y_; }
  /// Discrete data: every block's parameters (learned weights) and update states.
  const std::vector<double>& discrete() const { return d_; }
  /// The integrator's interpolant (k-th derivative) within the last step; for step observers (the
  /// progress callback runs after every step) that locate events precisely.
  void interpolate(double t, int k, double* out) const { driver_->interpolate(t, k, out); }
  /// The state component that limited the last step (largest weighted local error).
  std::size_t stepLimitingComponent() const { return driver_->largestErrorComponent(); }
  double lastStep() const { return driver_->lastStep(); }
  const DelayBank& history() const { return bank_; }
  SolverStats stats() const { return previous_stats_ + driver_->stats(); }
  const Engine& engine() const { return engine_; }
  /// Whether output group g's samples come from the steps' evaluations (recorded measures,
  /// RunSettings::measures_from_steps), and whether the sites' accelerations come from the
  /// integrator's interpolant.
  bool samplesFromSteps(std::size_t g) const { return rec_offset_[g] != std::numeric_limits<std::size_t>::max(); }
  bool sitesFromDerivative() const { return sites_from_derivative_; }
  const RunSettings& settings() const { return settings_; }
  /// Breakpoint times of this model from t0 = 0.
  std::vector<double> breakpoints() const;

 private:
  /// "; the largest weighted local error ... is in <state>" for a solver failure's message
  /// (empty when the integrator does not say).
  std::string limitingComponentNote() const;
  std::string checkpoint_tag_;
  struct Sampler {
    std::uint64_t next = 0;          // index of the next sample (time = next / rate)
    std::uint64_t window = 0;        // current window index (reducers)
    std::uint64_t count = 0;         // samples in the current window
    std::vector<double> sum;         // sums (max, counts) in the current window
    std::vector<double> run;         // reducer Events: consecutive samples in the current run;
                                     // Jerk: jerk samples in the current window
    std::vector<double> prev;        // reducer Jerk: 4 per column, the last acceleration and
                                     // whether there is one
  };
  void reduce(std::size_t g, double ts, const double* row, OutputSink& sink);
  void recordHistory(bool first, bool at_stop = false);
  void recordSample(bool jump);
  void takeSamples(OutputSink& sink, double t_to, bool after_step);
  // The recorded measures (measures_from_steps): at the accepted step's end, from the
  // corrector's evaluation (or sensed there, `exact`, at stops and where the integrator's
  // last evaluation is elsewhere).
  void endStepRecord(bool exact);
  void senseRecord(std::vector<double>& out);
  double nextStopBeforeEnd() const;
  double nextStop(double before_end) const;
  /// Integrator::setHorizon where no checkpoint, breakpoint or update lies ahead (s).
  static constexpr double kHorizonWithoutStops = 1.0;
  bool atBreakpoint(double t) const;  // within the stop tolerance of a breakpoint
  bool runUpdates(double t);
  int rhs(double t, const double* y, double* ydot);

  const Engine& engine_;
  RunSettings settings_;
  std::mt19937_64 rng_;
  double t_ = 0;
  std::vector<double> y_;
  std::vector<double> d_;
  std::vector<std::uint64_t> updates_done_;  // per block: updates made (next at (n+1)·interval)
  std::vector<bool> due_;
  DelayBank bank_;
  Workspace ws_;
  Workspace sample_ws_;
  std::unique_ptr<Integrator> driver_;  // makeIntegrator(): solver.method
  SolverStats previous_stats_;  // from before a restore
  std::vector<Sampler> samplers_;
  std::vector<double> breakpoints_;
  std::uint64_t checkpoints_written_ = 0;  // periodic checkpoints passed
  std::uint64_t checkpoint_files_ = 0;     // files written (periodic and final)
  std::vector<double> row_, yi_, ydot_, hist_values_, hist_slopes_;
  std::vector<std::pair<double, std::size_t>> due_samples_;  // (time, group) due in a step
  Interpolant interp_;  // the integrator's, within the last step
  // Measures from the steps' evaluations: the source measure groups recorded, each group's
  // offset in a record row (npos: sampled on its own), and the rows of the last RHS
  // evaluation (at rec_cur_t_), of the last step's end and of the step's before.
  bool record_ = false;
  bool sites_from_derivative_ = false;  // the sites' accelerations from interpolate(t, 1)
  std::vector<std::size_t> rec_sources_, rec_offset_;
  std::vector<double> rec_cur_, rec_prev_, rec_end_, sample_ydot_;
  double rec_cur_t_ = -1, rec_prev_t_ = 0, rec_end_t_ = 0;
};

}  // namespace fetalsim::dynamics
