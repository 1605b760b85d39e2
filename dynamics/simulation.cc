#include "dynamics/simulation.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <limits>
#include <sstream>
#include <stdexcept>

#include "dynamics/binary_io.h"
#include "dynamics/checkpoint.h"

namespace fetalsim::dynamics {

namespace {
std::string num(double v) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.9g", v);
  return buf;
}

SolverOptions withDelayStepLimit(const Engine& engine, SolverOptions o) {
  // Keep every step below the smallest non-zero delay, so that no delayed read falls inside
  // the step being taken (DESIGN.md). max_step 0 means "half the smallest delay".
  const double dmin = engine.minDelay();
  if (dmin > 0) {
    if (o.max_step <= 0) o.max_step = 0.5 * dmin;
    if (o.max_step >= dmin)
      throw std::invalid_argument("solver.max_step = " + std::to_string(o.max_step) +
                                  " must be below the smallest delay " + std::to_string(dmin));
  }
  return o;
}

// Two stop times closer than this are one stop (64 ulp of the larger; the smallest step any
// method takes is far longer). 3 × 0.05 (a breakpoint) and 0.15 (a checkpoint) differ by
// 1 ulp: taken as two stops, the integrator is asked for a step of 1 ulp, which CVODE
// refuses (CV_TOO_CLOSE).
double stopTolerance(double t) { return 64.0 * std::numeric_limits<double>::epsilon() * std::max(1.0, std::abs(t)); }
// Whether a time t has reached an event at `target` (within the stop tolerance).
bool reached(double t, double target) { return t >= target - stopTolerance(target); }

IntegratorModel integratorModel(const Engine& engine) {
  IntegratorModel m;
  m.n = engine.stateSize();
  if (engine.hasMultibody()) {
    m.body = &engine.multibody();
    m.q_offset = engine.qSlice().offset;
    m.nq = engine.qSlice().size;
    m.u_offset = engine.uSlice().offset;
    m.nu = engine.uSlice().size;
  }
  m.min_delay = engine.minDelay();
  return m;
}
}  // namespace

Simulation::Simulation(const Engine& engine, const RunSettings& settings, std::uint64_t seed)
    : engine_(engine),
      settings_(settings),
      rng_(seed),
      y_(engine.stateSize(), 0.0),
      d_(engine.discreteSize(), 0.0),
      updates_done_(engine.numBlocks(), 0),
      due_(engine.numBlocks(), false),
      bank_(engine.makeDelayBank(settings.history_step > 0     ? settings.history_step
                                 : settings.solver.max_step > 0 ? settings.solver.max_step
                                                                : 0.5 * engine.minDelay())),
      ws_(engine.makeWorkspace()),
      sample_ws_(engine.makeWorkspace()),
      driver_(makeIntegrator(integratorModel(engine), withDelayStepLimit(engine, settings.solver),
                             [this](double t, const double* y, double* ydot) { return rhs(t, y, ydot); },
                             [this](double t, const double* y, double* ydot) {
                               engine_.evaluate(t, y, bank_, d_.data(), ws_, ydot);
                               return 0;
                             },
                             settings.solver.linearised_jacobian_columns ? RhsFunction(
                             [this](double t, const double* y, double* ydot) {
                               // A Jacobian column (EvalContext::jacobian_column), the flag
                               // cleared however the evaluation ends.
                               struct Column {
                                 bool& flag;
                                 explicit Column(bool& f) : flag(f) { flag = true; }
                                 ~Column() { flag = false; }
                               } column(ws_.jacobian_column);
                               engine_.evaluate(t, y, bank_, d_.data(), ws_, ydot);
                               return 0;
                             }) : RhsFunction{})) {
  if (settings_.sampling.size() != engine.outputGroups().size())
    throw std::invalid_argument("Simulation: one sampling setting per output group expected");
  samplers_.resize(settings_.sampling.size());
  for (std::size_t g = 0; g < samplers_.size(); ++g) {
    samplers_[g].sum.assign(engine.outputGroups()[g].width(), 0.0);
    samplers_[g].run.assign(engine.outputGroups()[g].width(), 0.0);
    samplers_[g].prev.assign(4 * engine.outputGroups()[g].width(), 0.0);
    if (engine.outputGroups()[g].isReducer() && settings_.sampling[g].rate > 0 && !(settings_.sampling[g].window > 0))
      throw std::invalid_argument("output group '" + engine.outputGroups()[g].name +
                                  "' is a window reducer: its window must be > 0");
  }
  std::size_t width = 0;
  for (const auto& g : engine.outputGroups()) width = std::max(width, g.width());
  row_.assign(width, 0.0);
  yi_.assign(engine.stateSize(), 0.0);
  ydot_.assign(engine.stateSize(), 0.0);
  hist_values_.assign(engine.numDelayedSignals(), 0.0);
  hist_slopes_.assign(engine.numDelayedSignals(), 0.0);
  breakpoints_ = breakpoints();
  interp_ = [this](double t, double* y) { driver_->interpolate(t, 0, y); };
  // Measures from the steps' evaluations: the sampled measure groups that an evaluation's
  // sense gives (a reducer: its source), each recorded once.
  const auto& groups = engine.outputGroups();
  rec_offset_.assign(groups.size(), std::numeric_limits<std::size_t>::max());
  if (settings_.measures_from_steps && driver_->evaluatesAtStepEnd()) {
    std::vector<std::size_t> at(groups.size(), std::numeric_limits<std::size_t>::max());
    std::size_t width = 0;
    for (std::size_t g = 0; g < groups.size(); ++g) {
      if (!(settings_.sampling[g].rate > 0) || !engine.measureFromEvaluation(g)) continue;
      const std::size_t src = groups[g].isReducer() ? static_cast<std::size_t>(groups[g].source) : g;
      if (at[src] == std::numeric_limits<std::size_t>::max()) {
        at[src] = width;
        width += groups[src].width();
        rec_sources_.push_back(src);
      }
      rec_offset_[g] = at[src];
    }
    record_ = width > 0;
    rec_cur_.assign(width, 0.0);
    rec_prev_.assign(width, 0.0);
    rec_end_.assign(width, 0.0);
  }
  sites_from_derivative_ = settings_.measures_from_steps && driver_->interpolatesDerivative();
  if (sites_from_derivative_) sample_ydot_.assign(engine.stateSize(), 0.0);
}

std::vector<double> Simulation::breakpoints() const {
  std::vector<double> b;
  for (double d : engine_.delays())
    for (int k = 1; k <= settings_.breakpoint_order; ++k) b.push_back(k * d);
  std::sort(b.begin(), b.end());
  b.erase(std::unique(b.begin(), b.end()), b.end());
  return b;
}

// The integrator's RHS (its corrector's evaluations; difference quotients call the engine
// directly): with recorded measures, each evaluation's rows of them, kept until the next.
int Simulation::rhs(double t, const double* y, double* ydot) {
  engine_.evaluate(t, y, bank_, d_.data(), ws_, ydot);
  if (record_) {
    for (std::size_t src : rec_sources_) engine_.sampleFrom(src, t, y, d_.data(), ws_, rec_cur_.data() + rec_offset_[src]);
    rec_cur_t_ = t;
  }
  return 0;
}

// The recorded measures at the end of the step just taken (t_, y_): the corrector's last
// evaluation if it was at t_ (its state within the corrector's convergence tolerance of y_),
// else (`exact`, or no evaluation at t_) sensed at (t_, y_). The step's start keeps the
// previous end.
void Simulation::endStepRecord(bool exact) {
  if (!record_) return;
  std::swap(rec_prev_, rec_end_);
  rec_prev_t_ = rec_end_t_;
  if (!exact && rec_cur_t_ == t_)
    std::copy(rec_cur_.begin(), rec_cur_.end(), rec_end_.begin());
  else
    senseRecord(rec_end_);
  rec_end_t_ = t_;
}

void Simulation::senseRecord(std::vector<double>& out) {
  engine_.prepareSample(Engine::SampleNeeds::Sense, t_, y_.data(), bank_, d_.data(), sample_ws_);
  for (std::size_t src : rec_sources_)
    engine_.sampleFrom(src, t_, y_.data(), d_.data(), sample_ws_, out.data() + rec_offset_[src], nullptr, &bank_);
}

// Record the delayed signals at the current (t_, y_), after advancing the blocks' between-step
// states to t_ (Engine::acceptStep). Slopes come from the integrator's interpolant (k = 1) after a step,
// and from one RHS evaluation at the start, where the right-sided derivative is wanted.
// With settings.history_step > 0 a step that ends within history_step of the last sample only
// advances the between-step states; a stop is always recorded.
void Simulation::recordHistory(bool first, bool at_stop) {
  if (engine_.numDelayedSignals() == 0) {
    if (engine_.hasStepStates())
      engine_.acceptStep(t_, y_.data(), nullptr, bank_, d_.data(), ws_, nullptr, nullptr, first ? nullptr : &interp_);
    return;
  }
  if (first) {
    // A history to read during the first evaluations: the initial values, held (the reads at
    // t0 - D <= t0 see only this), then the same with the right-sided slopes at t0.
    std::fill(hist_values_.begin(), hist_values_.end(), 0.0);
    std::fill(hist_slopes_.begin(), hist_slopes_.end(), 0.0);
    bank_.reset(t_, hist_values_.data(), hist_slopes_.data());
    engine_.acceptStep(t_, y_.data(), nullptr, bank_, d_.data(), ws_, hist_values_.data(), hist_slopes_.data(), nullptr);
    bank_.reset(t_, hist_values_.data(), hist_slopes_.data());
    engine_.evaluate(t_, y_.data(), bank_, d_.data(), ws_, ydot_.data());
    engine_.acceptStep(t_, y_.data(), ydot_.data(), bank_, d_.data(), ws_, hist_values_.data(),
                       hist_slopes_.data(), nullptr);
    bank_.reset(t_, hist_values_.data(), hist_slopes_.data());
    return;
  }
  if (settings_.history_step > 0 && !at_stop && t_ - bank_.lastTime() < settings_.history_step) {
    engine_.acceptStep(t_, y_.data(), nullptr, bank_, d_.data(), ws_, nullptr, nullptr, &interp_);
    return;
  }
  recordSample(false);
}

// The delayed signals at (t_, y_) with the interpolant's slopes, into the history: a new
// sample, or (jump) a second one at the last sample's time.
void Simulation::recordSample(bool jump) {
  driver_->interpolate(t_, 1, ydot_.data());
  engine_.acceptStep(t_, y_.data(), ydot_.data(), bank_, d_.data(), ws_, hist_values_.data(),
                     hist_slopes_.data(), &interp_);
  if (jump)
    bank_.pushJump(t_, hist_values_.data(), hist_slopes_.data());
  else
    bank_.push(t_, hist_values_.data(), hist_slopes_.data());
}

void Simulation::start() {
  t_ = 0;
  engine_.initialState(rng_, y_.data());
  engine_.initialDiscrete(rng_, d_.data());
  engine_.paramsChanged(ws_);
  engine_.paramsChanged(sample_ws_);
  engine_.normalize(y_.data());
  driver_->reinit(t_, y_.data());
  recordHistory(true);
  if (record_) {
    senseRecord(rec_end_);
    rec_prev_ = rec_end_;
    rec_prev_t_ = rec_end_t_ = t_;
  }
}

// Every sample due up to t_to (the end of the last step, or the start), taken from the
// integrator's interpolant over the last step; a sample at the step's end is the state itself. The samples
// of all groups are taken in time order, and the groups due at one time share one
// interpolation and one evaluation (sites, measures).
void Simulation::takeSamples(OutputSink& sink, double t_to, bool after_step) {
  const auto& groups = engine_.outputGroups();
  due_samples_.clear();
  for (std::size_t g = 0; g < groups.size(); ++g) {
    const GroupSampling& gs = settings_.sampling[g];
    if (gs.rate <= 0) continue;
    for (std::uint64_t n = samplers_[g].next;; ++n) {
      const double ts = static_cast<double>(n) / gs.rate;
      if (!(ts <= t_to)) break;
      due_samples_.emplace_back(ts, g);
    }
  }
  // By time; at one time the groups that sense elsewhere (between-step states) last, since
  // they overwrite the workspace the others read.
  std::sort(due_samples_.begin(), due_samples_.end(), [&](const auto& a, const auto& b) {
    if (a.first != b.first) return a.first < b.first;
    const bool ea = engine_.sampleSensesElsewhere(a.second), eb = engine_.sampleSensesElsewhere(b.second);
    if (ea != eb) return eb;
    return a.second < b.second;
  });
  constexpr std::size_t npos = std::numeric_limits<std::size_t>::max();
  const bool derivative = after_step && sites_from_derivative_;
  for (std::size_t i = 0; i < due_samples_.size();) {
    const double ts = due_samples_[i].first;
    std::size_t j = i;
    auto level = Engine::SampleNeeds::Nothing;
    bool accelerations = false;  // a group needs the segments' accelerations, read from u̇
    bool state = false;          // a group reads the state at ts
    for (; j < due_samples_.size() && due_samples_[j].first == ts; ++j) {
      const std::size_t g = due_samples_[j].second;
      if (rec_offset_[g] != npos) continue;  // from the recorded rows
      state = true;
      auto need = engine_.sampleNeeds(g);
      if (need == Engine::SampleNeeds::Evaluation && derivative) {
        need = Engine::SampleNeeds::Kinematics;
        accelerations = true;
      }
      level = std::max(level, need);
    }
    if (state) {
      if (ts == t_)
        std::copy(y_.begin(), y_.end(), yi_.begin());
      else
        driver_->interpolate(ts, 0, yi_.data());
      engine_.prepareSample(level, ts, yi_.data(), bank_, d_.data(), sample_ws_);
      if (accelerations) {
        driver_->interpolate(ts, 1, sample_ydot_.data());
        engine_.sampleAccelerations(sample_ydot_.data(), sample_ws_);
      }
    }
    for (; i < j; ++i) {
      const std::size_t g = due_samples_[i].second;
      if (rec_offset_[g] != npos) {
        // Linear between the recorded rows at the last step's start and end.
        const std::size_t off = rec_offset_[g], w = engine_.outputGroups()[groups[g].isReducer() ? groups[g].source : g].width();
        const double span = rec_end_t_ - rec_prev_t_;
        const double a = ts >= rec_end_t_ || !(span > 0) ? 1.0 : (ts - rec_prev_t_) / span;
        for (std::size_t c = 0; c < w; ++c) row_[c] = rec_prev_[off + c] + a * (rec_end_[off + c] - rec_prev_[off + c]);
      } else {
        engine_.sampleFrom(g, ts, yi_.data(), d_.data(), sample_ws_, row_.data(), &interp_, &bank_);
      }
      ++samplers_[g].next;
      reduce(g, ts, row_.data(), sink);
    }
  }
}

// One sample of group g: appended as it is, or into the current window. Window reducers: the
// samples with ts in [w·window, (w+1)·window) reduced into one row, stamped with the window's
// end and emitted when the next window begins.
void Simulation::reduce(std::size_t g, double ts, const double* row, OutputSink& sink) {
  const GroupSampling& gs = settings_.sampling[g];
  const OutputGroupSpec& spec = engine_.outputGroups()[g];
  Sampler& s = samplers_[g];
  const std::size_t width = spec.width();
  if (gs.window <= 0) {
    sink.append(g, ts, row);
    return;
  }
  using Op = ColumnReduction::Op;
  const auto w = static_cast<std::uint64_t>(std::floor(ts / gs.window));
  if (w != s.window && s.count > 0) {
    for (std::size_t c = 0; c < width; ++c) {
      if (!spec.isReducer() || spec.reductions[c].op == Op::Mean) s.sum[c] /= static_cast<double>(s.count);
      if (spec.isReducer() && spec.reductions[c].op == Op::Jerk) {
        s.sum[c] = s.run[c] > 0 ? s.sum[c] / s.run[c] : std::numeric_limits<double>::quiet_NaN();
        s.run[c] = 0;
      }
    }
    sink.append(g, static_cast<double>(s.window + 1) * gs.window, s.sum.data());
    std::fill(s.sum.begin(), s.sum.end(), 0.0);
    s.count = 0;
  }
  s.window = w;
  if (!spec.isReducer()) {
    for (std::size_t c = 0; c < width; ++c) s.sum[c] += row[c];
  } else {
    for (std::size_t c = 0; c < width; ++c) {
      const ColumnReduction& r = spec.reductions[c];
      const double v = row[r.column];
      switch (r.op) {
        case Op::Mean:
          s.sum[c] += v;
          break;
        case Op::Max:
          s.sum[c] = s.count == 0 ? v : std::max(s.sum[c], v);
          break;
        case Op::Events: {
          // A run of n samples lasts n / rate seconds: an event once n > min_duration·rate,
          // counted at the sample that makes it one.
          s.run[c] = v > 0.5 ? s.run[c] + 1.0 : 0.0;
          if (s.run[c] == std::floor(r.min_duration * gs.rate) + 1.0) s.sum[c] += 1.0;
          break;
        }
        case Op::Jerk: {
          // Backward difference of the accelerations at consecutive grid samples.
          double* p = &s.prev[4 * c];
          const double* a = row + r.column;
          if (p[3] > 0) {
            const double dx = a[0] - p[0], dy = a[1] - p[1], dz = a[2] - p[2];
            s.sum[c] += std::sqrt(dx * dx + dy * dy + dz * dz) * gs.rate;
            s.run[c] += 1.0;
          }
          p[0] = a[0];
          p[1] = a[1];
          p[2] = a[2];
          p[3] = 1.0;
          break;
        }
      }
    }
  }
  ++s.count;
}

// The next stop after t_: the earliest of the end, the next checkpoint, breakpoint and update
// that t_ has not reached (Simulation's reached(): events within the stop tolerance of t_ are
// past). Events within the tolerance of one another are one stop, at the end if the end is
// one of them, else at the earliest.
// `before_end` is nextStopBeforeEnd().
double Simulation::nextStop(double before_end) const {
  const double stop = std::min(before_end, settings_.duration);
  return std::abs(stop - settings_.duration) <= stopTolerance(settings_.duration) ? settings_.duration : stop;
}

// The earliest checkpoint, breakpoint or update that t_ has not reached (+infinity if none):
// the stops that do not depend on the run's duration.
double Simulation::nextStopBeforeEnd() const {
  double stop = std::numeric_limits<double>::infinity();
  auto consider = [&](double c) {
    if (!reached(t_, c)) stop = std::min(stop, c);
  };
  if (settings_.checkpoint_interval > 0)
    consider(static_cast<double>(checkpoints_written_ + 1) * settings_.checkpoint_interval);
  for (auto it = std::upper_bound(breakpoints_.begin(), breakpoints_.end(), t_); it != breakpoints_.end(); ++it)
    if (!reached(t_, *it)) {
      consider(*it);
      break;
    }
  const auto& iv = engine_.updateIntervals();
  for (std::size_t i = 0; i < iv.size(); ++i)
    if (iv[i] > 0) consider(static_cast<double>(updates_done_[i] + 1) * iv[i]);
  return stop;
}

bool Simulation::atBreakpoint(double t) const {
  auto it = std::lower_bound(breakpoints_.begin(), breakpoints_.end(), t - stopTolerance(t));
  return it != breakpoints_.end() && *it <= t + stopTolerance(t);
}

// Discrete updates due at t (t = n·interval of a block); true if any ran.
bool Simulation::runUpdates(double t) {
  const auto& iv = engine_.updateIntervals();
  bool any = false;
  for (std::size_t i = 0; i < iv.size(); ++i) {
    due_[i] = iv[i] > 0 && reached(t, static_cast<double>(updates_done_[i] + 1) * iv[i]);
    any = any || due_[i];
  }
  if (!any) return false;
  engine_.update(t, y_.data(), bank_, d_.data(), ws_, due_);
  engine_.paramsChanged(sample_ws_);
  for (std::size_t i = 0; i < iv.size(); ++i)
    if (due_[i]) ++updates_done_[i];
  return true;
}

void Simulation::run(OutputSink& sink, const std::string& checkpoint_dir,
                     const ProgressFn& progress, const CheckpointFn& on_checkpoint) {
  takeSamples(sink, t_, false);  // samples due at the start (none after a restore)
  double abort_at = std::numeric_limits<double>::infinity();
  long steps_since_stop = 0;
  double last_stop = t_;
  while (!reached(t_, settings_.duration)) {
    if (t_ >= abort_at) std::_Exit(137);  // testing aid: a kill after a checkpoint
    const double before_end = nextStopBeforeEnd();
    const double stop = nextStop(before_end);
    // CVODE's mxstep counts steps per CVode call, and this loop calls it once per step: the
    // limit is enforced here, as the most steps between two stops.
    if (++steps_since_stop > settings_.solver.max_num_steps)
      throw SolverError("more than solver.max_steps = " + std::to_string(settings_.solver.max_num_steps) +
                            " steps between t = " + num(last_stop) + " and t = " + num(t_) +
                            " s (the step size collapsed; last step " + num(driver_->lastStep()) + " s)" +
                            limitingComponentNote(),
                        -1, t_);
    const double t_before = t_;
    // Where the steps head beyond this stop, whatever the duration (Integrator::setHorizon):
    // the next checkpoint, breakpoint or update, or a second on without any.
    driver_->setHorizon(std::isfinite(before_end) ? before_end : t_ + kHorizonWithoutStops);
    try {
      t_ = driver_->step(stop);
    } catch (const SolverError& e) {
      throw SolverError(e.what() + limitingComponentNote(), e.flag(), e.time());
    }
    if (!(t_ > t_before))  // CVODE goes on when t + h == t; a step without progress is a failure
      throw SolverError("the step size fell below the floating-point resolution of t = " + num(t_) +
                            " s (last step " + num(driver_->lastStep()) + " s)" + limitingComponentNote(),
                        -1, t_);
    std::copy(driver_->y(), driver_->y() + y_.size(), y_.begin());
    endStepRecord(false);
    recordHistory(false, driver_->reachedStop());
    takeSamples(sink, t_, true);
    if (progress) progress(t_, settings_.duration);
    if (!driver_->reachedStop()) continue;
    // A stop: restart the integrator from the state reached (after renormalising the
    // quaternions), then write a checkpoint if one is due.
    t_ = stop;
    steps_since_stop = 0;
    last_stop = t_;
    const bool updated = runUpdates(t_);
    // Recorded signals may depend on the parameters the update changed: record them again,
    // as a jump in the history at t_ (DelayBank::pushJump).
    if (updated && engine_.hasRecordedSignals() && engine_.numDelayedSignals() > 0) recordSample(true);
    const bool at_end = reached(t_, settings_.duration);
    const bool ck_due = settings_.checkpoint_interval > 0 &&
                        reached(t_, static_cast<double>(checkpoints_written_ + 1) * settings_.checkpoint_interval);
    const bool at_breakpoint = atBreakpoint(t_);
    // A stop that is only a discrete update keeps the integrator's history unless asked.
    if (updated && !at_end && !ck_due && !at_breakpoint && !settings_.reinit_after_update) continue;
    engine_.normalize(y_.data());
    driver_->reinit(t_, y_.data());
    if (record_) {
      // The next step starts from the renormalised state, as a resumed run does.
      senseRecord(rec_end_);
      rec_end_t_ = t_;
    }
    if (ck_due || at_end) {
      sink.flush(t_, stats());
      if (ck_due) ++checkpoints_written_;
      if (!checkpoint_dir.empty()) {
        ++checkpoint_files_;
        const auto path = writeCheckpoint(checkpoint_dir, checkpoint_files_,
                                          [&](std::ostream& os) { writeCheckpointPayload(os, sink); });
        if (on_checkpoint) on_checkpoint(path.string());
      }
      if (ck_due && settings_.abort_after_checkpoint > 0 &&
          static_cast<long>(checkpoints_written_) == settings_.abort_after_checkpoint)
        abort_at = t_ + 0.5 * settings_.checkpoint_interval;
    }
  }
}

std::string Simulation::limitingComponentNote() const {
  const std::size_t i = driver_->largestErrorComponent();
  if (i >= y_.size()) return "";
  const std::vector<std::string> names = engine_.stateComponentNames();
  if (i >= names.size()) return "";
  return "; the largest weighted local error estimate of the last step tried is in " + names[i] +
         " (last accepted value " + num(y_[i]) + ")";
}

std::string Simulation::checkpoint(const OutputSink& sink) const {
  std::ostringstream os(std::ios::binary);
  writeCheckpointPayload(os, sink);
  return os.str();
}

void Simulation::writeCheckpointPayload(std::ostream& os, const OutputSink& sink) const {
  io::writeString(os, checkpoint_tag_);
  io::write(os, t_);
  io::write(os, static_cast<std::uint64_t>(y_.size()));
  io::writeArray(os, y_.data(), y_.size());
  bank_.save(os);
  std::ostringstream rng_text;
  rng_text << rng_;
  io::writeString(os, rng_text.str());
  io::write(os, checkpoints_written_);
  io::write(os, checkpoint_files_);
  io::writeVector(os, d_);
  io::write(os, static_cast<std::uint64_t>(updates_done_.size()));
  for (auto n : updates_done_) io::write(os, n);
  const SolverStats s = stats();
  const long counters[] = {s.steps, s.rhs_evals, s.error_test_fails, s.nonlin_iters,
                           s.nonlin_conv_fails, s.lin_iters, s.lin_conv_fails, s.jac_evals, s.reinits};
  for (long c : counters) io::write(os, c);
  io::write(os, static_cast<std::uint64_t>(samplers_.size()));
  for (const Sampler& sm : samplers_) {
    io::write(os, sm.next);
    io::write(os, sm.window);
    io::write(os, sm.count);
    io::writeVector(os, sm.sum);
    io::writeVector(os, sm.run);
    io::writeVector(os, sm.prev);
  }
  const auto rows = sink.rows();
  io::write(os, static_cast<std::uint64_t>(rows.size()));
  for (auto r : rows) io::write(os, r);
}

Simulation::CheckpointHead Simulation::peek(const std::string& payload) {
  std::istringstream is(payload, std::ios::binary);
  CheckpointHead h;
  h.tag = io::readString(is);
  h.t = io::read<double>(is);
  return h;
}

void Simulation::restore(const std::string& payload, OutputSink& sink) {
  std::istringstream is(payload, std::ios::binary);
  io::readString(is);  // the tag: see peek()
  t_ = io::read<double>(is);
  const auto n = io::read<std::uint64_t>(is);
  if (n != y_.size())
    throw std::runtime_error("checkpoint has " + std::to_string(n) + " states, the model " +
                             std::to_string(y_.size()));
  io::readArray(is, y_.data(), y_.size());
  bank_.load(is);
  std::istringstream rng_text(io::readString(is));
  rng_text >> rng_;
  checkpoints_written_ = io::read<std::uint64_t>(is);
  checkpoint_files_ = io::read<std::uint64_t>(is);
  d_ = io::readVector(is);
  if (d_.size() != engine_.discreteSize())
    throw std::runtime_error("checkpoint has " + std::to_string(d_.size()) + " discrete values, the model " +
                             std::to_string(engine_.discreteSize()));
  if (io::read<std::uint64_t>(is) != updates_done_.size())
    throw std::runtime_error("checkpoint has another set of blocks than the model");
  for (auto& n : updates_done_) n = io::read<std::uint64_t>(is);
  engine_.paramsChanged(ws_);
  engine_.paramsChanged(sample_ws_);
  SolverStats s;
  long* fields[] = {&s.steps, &s.rhs_evals, &s.error_test_fails, &s.nonlin_iters,
                    &s.nonlin_conv_fails, &s.lin_iters, &s.lin_conv_fails, &s.jac_evals, &s.reinits};
  for (long* f : fields) *f = io::read<long>(is);
  if (io::read<std::uint64_t>(is) != samplers_.size())
    throw std::runtime_error("checkpoint has another set of output groups than the model");
  for (Sampler& sm : samplers_) {
    sm.next = io::read<std::uint64_t>(is);
    sm.window = io::read<std::uint64_t>(is);
    sm.count = io::read<std::uint64_t>(is);
    sm.sum = io::readVector(is);
    sm.run = io::readVector(is);
    sm.prev = io::readVector(is);
  }
  std::vector<std::uint64_t> rows(io::read<std::uint64_t>(is));
  for (auto& r : rows) r = io::read<std::uint64_t>(is);
  sink.truncate(rows);
  driver_->reinit(t_, y_.data());
  if (record_) {
    senseRecord(rec_end_);
    rec_prev_ = rec_end_;
    rec_prev_t_ = rec_end_t_ = t_;
  }
  // The checkpoint's counters already include the restart made at that point, and the
  // driver's own counters start from zero again.
  previous_stats_ = s;
}

}  // namespace fetalsim::dynamics
