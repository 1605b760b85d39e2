#include "dynamics/engine.h"

#include <algorithm>
#include <cmath>
#include <map>
#include <stdexcept>

namespace fetalsim::dynamics {

std::size_t OutputGroupSpec::findColumn(const std::string& column) const {
  for (std::size_t c = 0; c < columns.size(); ++c)
    if (columns[c] == column) return c;
  throw std::invalid_argument("output group '" + name + "' has no column '" + column + "'");
}

Engine::Engine(std::unique_ptr<Multibody> body) : body_(std::move(body)) {}
Engine::~Engine() = default;

void Engine::setSites(std::vector<Site> sites) {
  if (finalized_) throw std::logic_error("Engine::setSites after finalize");
  sites_ = std::move(sites);
}

std::size_t Engine::addBlock(std::unique_ptr<OdeBlock> block) {
  if (finalized_) throw std::logic_error("Engine::addBlock after finalize");
  blocks_.push_back(std::move(block));
  return blocks_.size() - 1;
}

void Engine::finalize() {
  if (finalized_) return;
  // State layout: q, u, then each block's slice in registration order.
  nq_ = body_ ? body_->nq() : 0;
  nu_ = body_ ? body_->nu() : 0;
  n_ = nq_ + nu_;
  for (const auto& b : blocks_) {
    block_slices_.push_back({n_, b->stateSize()});
    n_ += b->stateSize();
  }
  if (n_ == 0) throw std::invalid_argument("model has no states");

  // Signals: the multibody's q and u, then each block's exports, named "owner.signal".
  std::map<std::string, std::size_t> by_name;
  auto add_signal = [&](const std::string& name) {
    if (!by_name.emplace(name, signal_names_.size()).second)
      throw std::invalid_argument("signal '" + name + "' declared twice");
    signal_names_.push_back(name);
  };
  if (body_) {
    for (const auto& c : body_->coordinateNames()) add_signal("multibody." + c);
    for (const auto& c : body_->speedNames()) add_signal("multibody." + c);
  }
  mb_signals_ = signal_names_.size();
  for (const auto& b : blocks_) {
    block_signal_offset_.push_back(signal_names_.size());
    for (const auto& s : b->signalNames()) add_signal(b->name() + "." + s);
  }
  // Recorded signals last: formed only when the delay lines record (never in the RHS).
  recorded_first_ = signal_names_.size();
  for (std::size_t i = 0; i < blocks_.size(); ++i) {
    block_recorded_offset_.push_back(signal_names_.size());
    const auto names = blocks_[i]->recordedSignalNames();
    for (const auto& s : names) add_signal(blocks_[i]->name() + "." + s);
    if (!names.empty()) recorded_blocks_.push_back(i);
  }
  // A recorded signal's and an update's inputs: ordinary signals, read at the recording or the
  // update time.
  auto resolve = [&](const OdeBlock& b, const std::vector<std::string>& names, const char* what) {
    std::vector<std::size_t> idx;
    for (const auto& n : names) {
      auto it = by_name.find(n);
      if (it == by_name.end())
        throw std::invalid_argument("block '" + b.name() + "': " + what + " '" + n + "' is no signal");
      if (it->second >= recorded_first_)
        throw std::invalid_argument("block '" + b.name() + "': " + what + " '" + n +
                                    "' is a recorded signal (only ordinary signals can be inputs)");
      idx.push_back(it->second);
    }
    return idx;
  };
  for (const auto& b : blocks_) {
    recorded_inputs_.push_back(resolve(*b, b->recordedInputs(), "recorded input"));
    update_inputs_.push_back(resolve(*b, b->updateInputs(), "update input"));
  }

  // Delayed reads: resolve names, collect distinct delays, give each delayed signal a column.
  signal_column_.assign(signal_names_.size(), -1);
  std::vector<std::pair<std::size_t, double>> raw;
  for (const auto& b : blocks_) {
    block_read_offset_.push_back(raw.size());
    for (const DelayedRead& r : b->delayedReads()) {
      auto it = by_name.find(r.signal);
      if (it == by_name.end())
        throw std::invalid_argument("block '" + b->name() + "' reads unknown signal '" + r.signal + "'");
      if (!(r.delay >= 0) || !std::isfinite(r.delay))
        throw std::invalid_argument("block '" + b->name() + "': delay of '" + r.signal +
                                    "' must be >= 0");
      if (it->second >= recorded_first_ && !(r.delay > 0))
        throw std::invalid_argument("block '" + b->name() + "' reads the recorded signal '" + r.signal +
                                    "' without a delay: a recorded signal exists only in the delay lines");
      raw.emplace_back(it->second, r.delay);
      if (r.delay > 0) delays_.push_back(r.delay);
    }
  }
  block_read_offset_.push_back(raw.size());
  std::sort(delays_.begin(), delays_.end());
  delays_.erase(std::unique(delays_.begin(), delays_.end()), delays_.end());
  for (const auto& [sig, delay] : raw) {
    Read rd{sig, 0, 0, delay == 0};
    if (!rd.immediate) {
      if (signal_column_[sig] < 0) {
        signal_column_[sig] = static_cast<long>(column_signal_.size());
        column_signal_.push_back(sig);
      }
      rd.column = static_cast<std::size_t>(signal_column_[sig]);
      rd.delay_index = static_cast<std::size_t>(
          std::lower_bound(delays_.begin(), delays_.end(), delay) - delays_.begin());
    }
    reads_.push_back(rd);
  }
  bank_columns_ = column_signal_.size();
  for (std::size_t i = 0; i < blocks_.size(); ++i)
    if (blocks_[i]->appliesForces()) force_block_.push_back(i);
  // Scratch and discrete data (parameters, then update states), block after block.
  for (const auto& b : blocks_) {
    block_scratch_.push_back({scratch_size_, b->scratchSize()});
    scratch_size_ += b->scratchSize();
    block_senses_.push_back(b->scratchSize() > 0 || b->makeWorkspace() != nullptr);
  }
  for (const auto& b : blocks_) {
    block_params_.push_back({discrete_size_, b->paramSize()});
    discrete_size_ += b->paramSize();
  }
  for (const auto& b : blocks_) {
    block_update_state_.push_back({discrete_size_, b->updateStateSize()});
    discrete_size_ += b->updateStateSize();
    const double iv = b->updateInterval();
    if (iv < 0) throw std::invalid_argument("block '" + b->name() + "': negative update interval");
    update_intervals_.push_back(iv);
  }
  // Between-step states last, so that the parameters and update states keep their places.
  for (std::size_t i = 0; i < blocks_.size(); ++i) {
    block_step_state_.push_back({discrete_size_, blocks_[i]->stepStateSize()});
    discrete_size_ += blocks_[i]->stepStateSize();
    if (blocks_[i]->stepStateSize() > 0) step_blocks_.push_back(i);
  }
  // Blocks whose signals() only exports values that every reader takes through a delay: an RHS
  // evaluation need not call it (the history records them after each step).
  rhs_skips_signals_.assign(blocks_.size(), false);
  for (std::size_t i = 0; i < blocks_.size(); ++i) {
    if (!blocks_[i]->signalsOnlyExport()) continue;
    const std::size_t first = block_signal_offset_[i], last = first + blocks_[i]->signalNames().size();
    bool read_now = false;
    for (const Read& rd : reads_)
      if (rd.immediate && rd.signal >= first && rd.signal < last) read_now = true;
    rhs_skips_signals_[i] = !read_now;
  }
  // A between-step state's signal holds its value from the start of the step being taken: it
  // may be read only through a delay (longer than any step: Simulation keeps the steps below
  // the smallest delay).
  for (std::size_t i = 0; i < blocks_.size(); ++i) {
    if (blocks_[i]->stepStateSize() == 0) continue;
    const std::size_t first = block_signal_offset_[i], last = first + blocks_[i]->signalNames().size();
    for (std::size_t b = 0; b < blocks_.size(); ++b)
      for (std::size_t r = block_read_offset_[b]; r < block_read_offset_[b + 1]; ++r)
        if (reads_[r].immediate && reads_[r].signal >= first && reads_[r].signal < last)
          throw std::invalid_argument("block '" + blocks_[b]->name() + "' reads '" + signal_names_[reads_[r].signal] +
                                      "' without a delay, but block '" + blocks_[i]->name() +
                                      "' advances it between steps: it can be read only through a delay");
  }

  // Output groups: q, u, energy, sites and poses of the multibody, then each block's states,
  // the blocks' discrete parameters, and the blocks' measures and their window reducers.
  auto add_group = [&](OutputGroupSpec g, GroupSource src) {
    groups_.push_back(std::move(g));
    group_source_.push_back(src);
  };
  if (body_) {
    add_group({"q", body_->coordinateNames()}, {GroupKind::Q});
    add_group({"u", body_->speedNames()}, {GroupKind::U});
    add_group({"energy", {"kinetic", "gravity", "limits", "springs", "contact", "total"}}, {GroupKind::Energy});
    if (!sites_.empty()) {
      std::vector<std::string> cols;
      for (const Site& st : sites_) {
        if (st.segment >= body_->segments() && st.segment != Site::kGround)
          throw std::invalid_argument("site '" + st.name + "' is on no segment");
        for (const char* c : {"px", "py", "pz", "vx", "vy", "vz", "ax", "ay", "az"}) cols.push_back(st.name + "." + c);
      }
      sites_group_ = static_cast<long>(groups_.size());
      add_group({"sites", cols}, {GroupKind::Sites});
      // The jerk index per site (MODEL.md §1.3): per-window mean of ‖d³p/dt³‖ from the
      // accelerations on a fine grid (off unless a scenario sets output.jerk_windows.rate).
      OutputGroupSpec jerk{"jerk_windows", {}};
      for (std::size_t i = 0; i < sites_.size(); ++i) {
        jerk.columns.push_back(sites_[i].name + ".jerk_mean");
        jerk.reductions.push_back({ColumnReduction::Op::Jerk, 9 * i + 6, 0.0});
      }
      jerk.source = sites_group_;
      jerk.default_rate = 0.0;
      jerk.default_window = 10.0;
      add_group(std::move(jerk), {GroupKind::Sites});
    }
  } else if (!sites_.empty()) {
    throw std::invalid_argument("sites need a body");
  }
  first_block_group_ = groups_.size();
  // A block without states or between-step outputs has no state group.
  for (std::size_t i = 0; i < blocks_.size(); ++i) {
    std::vector<std::string> cols = blocks_[i]->stateNames();
    for (auto& c : blocks_[i]->stepOutputNames()) cols.push_back(std::move(c));
    if (cols.empty()) continue;
    OutputGroupSpec g{blocks_[i]->name(), cols};
    g.default_rate = blocks_[i]->stateOutputRate();
    add_group(std::move(g), {GroupKind::BlockState, i});
  }
  // Discrete parameters (learned weights) of the blocks that have them: "<block>_params", a
  // matrix group shaped as the block declares.
  for (std::size_t i = 0; i < blocks_.size(); ++i) {
    if (blocks_[i]->paramSize() == 0) continue;
    OutputGroupSpec g{blocks_[i]->name() + "_params", {}, blocks_[i]->paramMatrices()};
    g.default_rate = blocks_[i]->paramOutputRate();
    if (g.matrices.empty()) g.matrices.push_back({"params", 1, blocks_[i]->paramSize(), {}, {}});
    for (const auto& m : g.matrices)
      if (m.rows == 0 || m.cols == 0 || m.name.empty() || m.name == "time")
        throw std::invalid_argument("block '" + blocks_[i]->name() + "': parameter matrix '" + m.name +
                                    "' needs a name other than 'time' and rows, cols > 0");
    if (g.width() != blocks_[i]->paramSize())
      throw std::invalid_argument("block '" + blocks_[i]->name() + "': its parameter matrices hold " +
                                  std::to_string(g.width()) + " values, not paramSize() = " +
                                  std::to_string(blocks_[i]->paramSize()));
    add_group(std::move(g), {GroupKind::BlockParams, i});
    param_group_block_.push_back(i);
  }
  // Measures and their reducers (a reducer's source is a measure of the same block).
  for (std::size_t i = 0; i < blocks_.size(); ++i) {
    const std::vector<MeasureGroup> ms = blocks_[i]->measureGroups();
    std::vector<std::size_t> index(ms.size(), 0);
    for (std::size_t m = 0; m < ms.size(); ++m) {
      const MeasureGroup& mg = ms[m];
      for (const auto& g : groups_)
        if (g.name == mg.name) throw std::invalid_argument("block '" + blocks_[i]->name() + "': output group '" + mg.name + "' declared twice");
      OutputGroupSpec g{mg.name, mg.columns};
      g.default_rate = mg.default_rate;
      if (mg.source < 0) {
        index[m] = groups_.size();
        add_group(std::move(g), {GroupKind::Measure, i, m, mg.from_evaluation});
        continue;
      }
      const auto src = static_cast<std::size_t>(mg.source);
      if (src >= m || ms[src].source >= 0)
        throw std::invalid_argument("block '" + blocks_[i]->name() + "': reducer '" + mg.name +
                                    "' must reduce a measure declared before it");
      if (mg.reductions.size() != mg.columns.size() || !(mg.default_window > 0))
        throw std::invalid_argument("block '" + blocks_[i]->name() + "': reducer '" + mg.name +
                                    "' needs one reduction per column and a default window > 0");
      for (const ColumnReduction& r : mg.reductions)
        if (r.column >= ms[src].columns.size())
          throw std::invalid_argument("block '" + blocks_[i]->name() + "': reducer '" + mg.name + "' reads no column " +
                                      std::to_string(r.column) + " of '" + ms[src].name + "'");
      g.source = static_cast<long>(index[src]);
      g.reductions = mg.reductions;
      g.default_window = mg.default_window;
      add_group(std::move(g), {GroupKind::Measure, i, src, ms[src].from_evaluation});
    }
  }
  // Segment poses, for drawing the body (analyze): position and orientation per segment.
  if (body_) {
    std::vector<std::string> cols;
    for (const auto& seg : body_->description().segments)
      for (const char* c : {"px", "py", "pz", "qw", "qx", "qy", "qz"}) cols.push_back(seg.name + "." + c);
    OutputGroupSpec g{"poses", cols};
    g.default_rate = 10.0;
    add_group(std::move(g), {GroupKind::Poses});
  }
  finalized_ = true;
}

std::vector<GroupedSlice> Engine::jacobianGroups() const {
  std::vector<GroupedSlice> out;
  for (std::size_t b = 0; b < blocks_.size(); ++b) {
    const std::size_t g = blocks_[b]->jacobianGroupSize(), size = block_slices_[b].size;
    if (g == 0 || size == 0 || size % g != 0) continue;
    bool immediate = false;
    for (std::size_t r = block_read_offset_[b]; r < block_read_offset_[b + 1]; ++r)
      if (reads_[r].immediate && reads_[r].signal >= mb_signals_) immediate = true;
    if (!immediate) out.push_back({block_slices_[b], g});
  }
  return out;
}

Workspace Engine::makeWorkspace() const {
  Workspace ws;
  const std::size_t nb = body_ ? body_->segments() : 0;
  if (body_) ws.mb = body_->makeScratch();
  ws.kinematics.resize(nb);
  ws.signals_now.assign(signal_names_.size(), 0.0);
  ws.signal_slopes.assign(signal_names_.size(), 0.0);
  ws.delayed.assign(reads_.size(), 0.0);
  ws.delay_weights.assign(delays_.size(), HermiteWeights{});
  ws.gravity = ForceBuffer("gravity", nu_, nb);
  ws.limits = ForceBuffer("joint limits", nu_, nb);
  ws.springs = ForceBuffer("joint springs", nu_, nb);
  ws.total = ForceBuffer("total", nu_, nb);
  for (std::size_t i : force_block_) ws.block_forces.emplace_back(blocks_[i]->name(), nu_, nb);
  ws.ydot.assign(n_, 0.0);
  ws.scratch.assign(scratch_size_, 0.0);
  for (const auto& b : blocks_) ws.blocks.push_back(b->makeWorkspace());
  ws.params_epoch.assign(blocks_.size(), 1);
  ws.sample_ydot.assign(n_, 0.0);
  ws.accelerations.assign(6 * nb, 0.0);
  ws.y_step.assign(n_, 0.0);
  std::size_t rec = 0, upd = 0;
  for (const auto& v : recorded_inputs_) rec = std::max(rec, v.size());
  for (const auto& v : update_inputs_) upd = std::max(upd, v.size());
  ws.recorded_in.assign(rec, 0.0);
  ws.recorded_in_slopes.assign(rec, 0.0);
  ws.update_inputs.assign(upd, 0.0);
  return ws;
}

DelayBank Engine::makeDelayBank(double expected_step) const {
  // Capacity for the longest delay at the expected step, with a margin; the bank grows if
  // steps turn out shorter.
  std::size_t cap = 16;
  if (!delays_.empty() && expected_step > 0)
    cap = std::max<std::size_t>(cap, static_cast<std::size_t>(2.0 * maxDelay() / expected_step) + 8);
  return DelayBank(bank_columns_, maxDelay(), cap);
}

void Engine::initialState(std::mt19937_64& rng, double* y0) const {
  if (body_) body_->initialState(y0, y0 + nq_);
  for (std::size_t i = 0; i < blocks_.size(); ++i)
    blocks_[i]->initialState(rng, y0 + block_slices_[i].offset);
}

std::vector<double> Engine::stateScales() const {
  std::vector<double> s(n_, 1.0);
  if (body_) body_->stateScales(s.data(), s.data() + nq_);
  for (std::size_t i = 0; i < blocks_.size(); ++i) blocks_[i]->stateScales(s.data() + block_slices_[i].offset);
  return s;
}

void Engine::initialDiscrete(std::mt19937_64& rng, double* d) const {
  for (std::size_t i = 0; i < blocks_.size(); ++i)
    blocks_[i]->initialParams(rng, d + block_params_[i].offset, d + block_update_state_[i].offset);
  for (std::size_t i : step_blocks_) blocks_[i]->initialStepState(d + block_step_state_[i].offset);
}

EvalContext Engine::context(std::size_t i, double t, const double* d, Workspace& ws) const {
  EvalContext ctx;
  ctx.t = t;
  ctx.signals_now = ws.signals_now.data();
  ctx.delayed = ws.delayed.data() + block_read_offset_[i];
  ctx.kinematics = &ws.kinematics;
  ctx.scratch = ws.scratch.data() + block_scratch_[i].offset;
  ctx.workspace = ws.blocks[i].get();
  ctx.params = d ? d + block_params_[i].offset : nullptr;
  ctx.params_epoch = ws.params_epoch[i];
  ctx.step_state = d && block_step_state_[i].size > 0 ? d + block_step_state_[i].offset : nullptr;
  ctx.jacobian_column = ws.jacobian_column;
  return ctx;
}

void Engine::prepare(double t, const double* y, const double* ydot, const DelayBank& history, const double* d,
                     Workspace& ws, bool with_slopes, bool signals_only) const {
  prepareSense(t, y, d, ws, signals_only);
  prepareSignals(t, y, ydot, history, d, ws, with_slopes);
}

void Engine::prepareSense(double t, const double* y, const double* d, Workspace& ws, bool signals_only) const {
  const double* q = y;
  const double* u = y + nq_;
  // 1. Mechanics, positions: unpack q, realize Position, segment poses.
  // 3. Mechanics, velocities: realize Velocity, segment velocities, q̇ (into ws.ydot).
  // (For the signals alone, a recording's, the poses and velocities are all that is read: the
  // tree's own forward kinematics gives them, and the Simbody scratch state is left alone.)
  if (body_) {
    if (signals_only) {
      body_->forwardKinematics(q, u, ws.kinematics);
    } else {
      body_->setPositions(*ws.mb, t, q, ws.kinematics);
      body_->setVelocities(*ws.mb, u, ws.kinematics, ws.ydot.data());
    }
  }
  // 2, 4, 5. What the blocks derive from the kinematics: muscle paths, skin pressure field,
  //    tactile samples (each block's sense(), into its scratch or typed workspace).
  //    (For the signals alone, the blocks whose signals do not read their sense are skipped.)
  for (std::size_t i = 0; i < blocks_.size(); ++i)
    if (block_senses_[i] && (!signals_only || blocks_[i]->signalsNeedSense()))
      blocks_[i]->sense(context(i, t, d, ws), y + block_slices_[i].offset);
}

void Engine::prepareSignals(double t, const double* y, const double* ydot, const DelayBank& history,
                            const double* d, Workspace& ws, bool with_slopes, bool rhs) const {
  // 6a. Delayed reads (non-zero delays) from the history, one locate per distinct delay; kept
  //     while t and the history are the same (they do not depend on y).
  if (!(ws.delayed_t == t && ws.delayed_bank == &history && ws.delayed_version == history.version())) {
    for (std::size_t k = 0; k < delays_.size(); ++k) ws.delay_weights[k] = history.locate(t - delays_[k]);
    for (std::size_t r = 0; r < reads_.size(); ++r) {
      const Read& rd = reads_[r];
      if (!rd.immediate) ws.delayed[r] = history.value(rd.column, ws.delay_weights[rd.delay_index]);
    }
    ws.delayed_t = t;
    ws.delayed_bank = &history;
    ws.delayed_version = history.version();
  }
  // 6b. Current signals: q and u, then each block's exports.
  std::copy(y, y + nq_ + nu_, ws.signals_now.begin());
  if (with_slopes && ydot) std::copy(ydot, ydot + nq_ + nu_, ws.signal_slopes.begin());
  for (std::size_t i = 0; i < blocks_.size(); ++i) {
    if (rhs && rhs_skips_signals_[i]) continue;
    const std::size_t off = block_signal_offset_[i];
    const Slice sl = block_slices_[i];
    blocks_[i]->signals(context(i, t, d, ws), y + sl.offset, (with_slopes && ydot) ? ydot + sl.offset : nullptr,
                        ws.signals_now.data() + off, with_slopes ? ws.signal_slopes.data() + off : nullptr);
  }
  // 6c. Zero-delay reads from the current signals.
  for (std::size_t r = 0; r < reads_.size(); ++r)
    if (reads_[r].immediate) ws.delayed[r] = ws.signals_now[reads_[r].signal];
}

void Engine::evaluate(double t, const double* y, const DelayBank& history, const double* d, Workspace& ws,
                      double* ydot) const {
  const double* q = y;
  const double* u = y + nq_;
  // Stages 1-6c: kinematics, sense, delayed reads, signals (those read now).
  prepareSense(t, y, d, ws, false);
  prepareSignals(t, y, nullptr, history, d, ws, false, true);
  if (body_) std::copy(ws.ydot.begin(), ws.ydot.begin() + static_cast<long>(nq_), ydot);  // q̇
  // 6d. Every block's derivatives.
  for (std::size_t i = 0; i < blocks_.size(); ++i) {
    const Slice sl = block_slices_[i];
    blocks_[i]->derivatives(context(i, t, d, ws), y + sl.offset, ydot + sl.offset);
  }
  if (!body_) return;
  // 7. Forces: each source into its own buffer, then the sum.
  ws.gravity.clear();
  ws.limits.clear();
  ws.springs.clear();
  body_->gravityForces(ws.kinematics, ws.gravity);
  body_->limitForces(q, u, ws.limits);
  body_->springForces(q, u, ws.springs);
  for (std::size_t k = 0; k < force_block_.size(); ++k) {
    const std::size_t i = force_block_[k];
    ws.block_forces[k].clear();
    blocks_[i]->forces(context(i, t, d, ws), y + block_slices_[i].offset, ws.block_forces[k]);
  }
  ForceBuffer& tot = ws.total;
  for (std::size_t j = 0; j < tot.mobility.size(); ++j)
    tot.mobility[j] = ws.gravity.mobility[j] + ws.limits.mobility[j] + ws.springs.mobility[j];
  for (std::size_t j = 0; j < tot.body.size(); ++j)
    tot.body[j] = ws.gravity.body[j] + ws.limits.body[j] + ws.springs.body[j];
  for (const ForceBuffer& fb : ws.block_forces) {
    for (std::size_t j = 0; j < tot.mobility.size(); ++j) tot.mobility[j] += fb.mobility[j];
    for (std::size_t j = 0; j < tot.body.size(); ++j) tot.body[j] += fb.body[j];
  }
  // 8. Mechanics, accelerations: u̇ from the applied forces.
  body_->accelerations(*ws.mb, tot, ydot + nq_);
}

void Engine::delayedSignals(double t, const double* y, const double* ydot, const DelayBank& history,
                            const double* d, Workspace& ws, double* values, double* slopes) const {
  // No delay line (the passive fetus): nothing to record, no preparation.
  if (bank_columns_ == 0) return;
  prepare(t, y, ydot, history, d, ws, true, true);
  // The recorded signals, from their inputs' current values and slopes.
  for (std::size_t i : recorded_blocks_) {
    const auto& in = recorded_inputs_[i];
    for (std::size_t k = 0; k < in.size(); ++k) {
      ws.recorded_in[k] = ws.signals_now[in[k]];
      ws.recorded_in_slopes[k] = ws.signal_slopes[in[k]];
    }
    const std::size_t off = block_recorded_offset_[i];
    blocks_[i]->recordedSignals(context(i, t, d, ws), ws.recorded_in.data(), ws.recorded_in_slopes.data(),
                                ws.signals_now.data() + off, ws.signal_slopes.data() + off);
  }
  for (std::size_t c = 0; c < bank_columns_; ++c) {
    values[c] = ws.signals_now[column_signal_[c]];
    slopes[c] = ydot ? ws.signal_slopes[column_signal_[c]] : 0.0;
  }
}

// The sensors need the segments' poses and velocities alone: the tree's own forward
// kinematics gives them at a twentieth of Simbody's realize (the Simbody scratch state is left
// where it was: nothing after a sense reads it before setting it again).
void Engine::senseBlock(std::size_t i, double t, const double* y, const double* d, Workspace& ws) const {
  if (body_) body_->forwardKinematics(y, y + nq_, ws.kinematics);
  if (block_senses_[i]) blocks_[i]->senseStepState(context(i, t, d, ws), y + block_slices_[i].offset);
}

// A block's sensing inside the last step: at its end the state given, elsewhere the
// interpolant's; the sense at the last time asked for is kept.
// With the delay lines given, the block's delayed reads are taken at t as well (readsAt: those
// alone, the last sense kept).
class Engine::BlockStepSense final : public StepSense {
 public:
  BlockStepSense(const Engine& e, std::size_t block, double t_end, const double* y_end, const double* d,
                 Workspace& ws, const Interpolant* interp, const DelayBank* history = nullptr)
      : e_(e), block_(block), t_end_(t_end), y_end_(y_end), d_(d), ws_(ws), interp_(interp), history_(history) {}
  const EvalContext& at(double t) override {
    if (!(sensed_ && t == t_sensed_)) {
      const double* y = y_end_;
      if (t != t_end_) {
        if (!interp_) throw std::logic_error("a between-step state asked for a state inside a step, without an interpolant");
        (*interp_)(t, ws_.y_step.data());
        y = ws_.y_step.data();
      }
      e_.senseBlock(block_, t, y, d_, ws_);
      sensed_ = true;
      t_sensed_ = t;
    }
    return readsAt(t);
  }
  const EvalContext& readsAt(double t) override {
    if (history_ && !(read_ && t == t_read_)) {
      e_.readDelayed(block_, t, *history_, ws_);
      read_ = true;
      t_read_ = t;
    }
    ctx_ = e_.context(block_, t, d_, ws_);
    return ctx_;
  }

 private:
  const Engine& e_;
  std::size_t block_;
  double t_end_;
  const double* y_end_;
  const double* d_;
  Workspace& ws_;
  const Interpolant* interp_;
  const DelayBank* history_;
  bool sensed_ = false, read_ = false;
  double t_sensed_ = 0, t_read_ = 0;
  EvalContext ctx_;
};

void Engine::acceptStep(double t, const double* y, const double* ydot, const DelayBank& history, double* d,
                        Workspace& ws, double* values, double* slopes, const Interpolant* interp) const {
  // The between-step states advanced over the step (each block senses where it needs to),
  // then the delayed signals at the accepted state, from the advanced states.
  for (std::size_t i : step_blocks_) {
    BlockStepSense sense(*this, i, t, y, d, ws, interp, &history);
    blocks_[i]->advanceStepState(sense, t, d + block_step_state_[i].offset);
  }
  if (values) delayedSignals(t, y, ydot, history, d, ws, values, slopes);
}

void Engine::update(double t, const double* y, const DelayBank& history, double* d, Workspace& ws,
                    const std::vector<bool>& which) const {
  // The updates read signals alone (OdeBlock::updateInputs): the blocks whose signals do not
  // read their sense are not sensed.
  prepare(t, y, nullptr, history, d, ws, false, true);
  for (std::size_t i = 0; i < blocks_.size(); ++i) {
    if (!which[i]) continue;
    EvalContext ctx = context(i, t, d, ws);
    const auto& in = update_inputs_[i];
    for (std::size_t k = 0; k < in.size(); ++k) ws.update_inputs[k] = ws.signals_now[in[k]];
    ctx.update_inputs = ws.update_inputs.data();
    blocks_[i]->update(ctx, y + block_slices_[i].offset, d + block_params_[i].offset,
                       d + block_update_state_[i].offset);
    ++ws.params_epoch[i];
  }
}

void Engine::paramsChanged(Workspace& ws) const {
  for (auto& e : ws.params_epoch) ++e;
}

std::size_t Engine::findGroup(const std::string& name) const {
  std::string there;
  for (std::size_t g = 0; g < groups_.size(); ++g) {
    if (groups_[g].name == name) return g;
    there += (g ? ", " : "") + groups_[g].name;
  }
  throw std::invalid_argument("no output group '" + name + "' (the model's groups: " + there + ")");
}

Engine::SampleNeeds Engine::sampleNeeds(std::size_t g) const {
  switch (group_source_[g].kind) {
    case GroupKind::Q:
    case GroupKind::U:
    case GroupKind::BlockState:
    case GroupKind::BlockParams:
      return SampleNeeds::Nothing;
    case GroupKind::Energy:
    case GroupKind::Poses:
      return SampleNeeds::Kinematics;
    case GroupKind::Measure:
      // A measure of between-step states senses inside the last step by itself.
      return measureReadsStepState(g) ? SampleNeeds::Nothing : SampleNeeds::Sense;
    case GroupKind::Sites:
      return SampleNeeds::Evaluation;
  }
  return SampleNeeds::Evaluation;
}

void Engine::prepareSample(SampleNeeds level, double t, const double* y, const DelayBank& history, const double* d,
                           Workspace& ws) const {
  switch (level) {
    case SampleNeeds::Nothing:
      return;
    case SampleNeeds::Kinematics:
      if (body_) {
        body_->setPositions(*ws.mb, t, y, ws.kinematics);
        body_->setVelocities(*ws.mb, y + nq_, ws.kinematics, ws.ydot.data());
      }
      return;
    case SampleNeeds::Sense:
      prepare(t, y, nullptr, history, d, ws, false);
      return;
    case SampleNeeds::Evaluation:
      // A full evaluation gives u̇, hence the segments' accelerations.
      evaluate(t, y, history, d, ws, ws.sample_ydot.data());
      if (body_) body_->bodyAccelerations(*ws.mb, ws.sample_ydot.data() + nq_, ws.accelerations.data());
      return;
  }
}

void Engine::sample(std::size_t g, double t, const double* y, const DelayBank& history, const double* d,
                    Workspace& ws, double* row, const Interpolant* interp) const {
  prepareSample(sampleNeeds(g), t, y, history, d, ws);
  sampleFrom(g, t, y, d, ws, row, interp, &history);
}

bool Engine::sampleSensesElsewhere(std::size_t g) const {
  const GroupSource& src = group_source_[g];
  return (src.kind == GroupKind::BlockState && block_step_state_[src.block].size > 0) || measureReadsStepState(g);
}

bool Engine::measureReadsStepState(std::size_t g) const {
  const GroupSource& src = group_source_[g];
  return src.kind == GroupKind::Measure && block_step_state_[src.block].size > 0 &&
         blocks_[src.block]->measureReadsStepState(src.measure);
}

bool Engine::measureFromEvaluation(std::size_t g) const {
  return group_source_[g].kind == GroupKind::Measure && group_source_[g].from_evaluation;
}

void Engine::sampleAccelerations(const double* ydot, Workspace& ws) const {
  if (body_) body_->bodyAccelerations(*ws.mb, ydot + nq_, ws.accelerations.data());
}

void Engine::readDelayed(std::size_t i, double t, const DelayBank& history, Workspace& ws) const {
  ws.delayed_t = std::numeric_limits<double>::quiet_NaN();  // block i's reads now at t, the others' kept
  for (std::size_t k = 0; k < delays_.size(); ++k) ws.delay_weights[k] = history.locate(t - delays_[k]);
  for (std::size_t r = block_read_offset_[i]; r < block_read_offset_[i + 1]; ++r) {
    const Read& rd = reads_[r];
    if (!rd.immediate) ws.delayed[r] = history.value(rd.column, ws.delay_weights[rd.delay_index]);
  }
}

void Engine::sampleFrom(std::size_t g, double t, const double* y, const double* d, Workspace& ws,
                        double* row, const Interpolant* interp, const DelayBank* history) const {
  const GroupSource& src = group_source_[g];
  const BodyKinematics& kin = ws.kinematics;
  switch (src.kind) {
    case GroupKind::Q:
      std::copy(y, y + nq_, row);
      return;
    case GroupKind::U:
      std::copy(y + nq_, y + nq_ + nu_, row);
      return;
    case GroupKind::Energy:
      row[0] = body_->kineticEnergy(*ws.mb);
      row[1] = body_->gravityPotential(ws.kinematics);
      row[2] = body_->limitPotential(y);
      row[3] = body_->springPotential(y);
      // The blocks' contact potentials (wall and self-contact springs) at these kinematics.
      row[4] = 0.0;
      for (std::size_t i = 0; i < blocks_.size(); ++i)
        if (block_senses_[i]) row[4] += blocks_[i]->potentialEnergy(context(i, t, d, ws), y + block_slices_[i].offset);
      row[5] = row[0] + row[1] + row[2] + row[3] + row[4];
      return;
    case GroupKind::Sites:
      // Per site p = o + R·s, v = v_o + ω × r, a = a_o + α × r + ω × (ω × r) with r = R·s.
      for (std::size_t i = 0; i < sites_.size(); ++i) {
        const std::size_t b = sites_[i].segment;
        if (b == Site::kGround) {
          for (int k = 0; k < 3; ++k) {
            row[9 * i + k] = sites_[i].p_B[k];
            row[9 * i + 3 + k] = row[9 * i + 6 + k] = 0.0;
          }
          continue;
        }
        const Eigen::Vector3d r = kin.R_WB(b) * sites_[i].p_B, w = kin.w_WB(b);
        const Eigen::Map<const Eigen::Vector3d> alpha(&ws.accelerations[6 * b]), a_o(&ws.accelerations[6 * b + 3]);
        const Eigen::Vector3d p = kin.p_WB(b) + r, v = kin.v_WB(b) + w.cross(r);
        const Eigen::Vector3d a = a_o + alpha.cross(r) + w.cross(w.cross(r));
        for (int k = 0; k < 3; ++k) {
          row[9 * i + k] = p[k];
          row[9 * i + 3 + k] = v[k];
          row[9 * i + 6 + k] = a[k];
        }
      }
      return;
    case GroupKind::Poses:
      for (std::size_t b = 0; b < kin.segments(); ++b) {
        const Eigen::Matrix3d R = kin.R_WB(b);
        const Eigen::Quaterniond qt(R);
        double* r = row + 7 * b;
        for (int k = 0; k < 3; ++k) r[k] = kin.p[3 * b + k];
        r[3] = qt.w();
        r[4] = qt.x();
        r[5] = qt.y();
        r[6] = qt.z();
      }
      return;
    case GroupKind::BlockState: {
      const Slice sl = block_slices_[src.block];
      std::copy(y + sl.offset, y + sl.offset + sl.size, row);
      if (block_step_state_[src.block].size > 0) {
        // Between-step states at t inside the last step, from what the block senses there.
        BlockStepSense sense(*this, src.block, t, y, d, ws, interp, history);
        blocks_[src.block]->sampleStepState(sense, t, d + block_step_state_[src.block].offset, row + sl.size);
      }
      return;
    }
    case GroupKind::BlockParams: {
      const Slice sl = block_params_[src.block];
      std::copy(d + sl.offset, d + sl.offset + sl.size, row);
      return;
    }
    case GroupKind::Measure:
      if (measureReadsStepState(g)) {
        BlockStepSense sense(*this, src.block, t, y, d, ws, interp, history);
        blocks_[src.block]->measureStepState(src.measure, sense, t, d + block_step_state_[src.block].offset, row);
        return;
      }
      blocks_[src.block]->measure(src.measure, context(src.block, t, d, ws), y + block_slices_[src.block].offset, row);
      return;
  }
}

void Engine::normalize(double* y) const {
  if (body_) body_->normalizeQuaternions(y);
}

std::vector<std::string> Engine::stateComponentNames() const {
  std::vector<std::string> names;
  names.reserve(n_);
  if (body_) {
    for (const auto& n : body_->coordinateNames()) names.push_back("q:" + n);
    for (const auto& n : body_->speedNames()) names.push_back("u:" + n);
  }
  for (const auto& b : blocks_)
    for (const auto& n : b->stateNames()) names.push_back(b->name() + ":" + n);
  return names;
}

}  // namespace fetalsim::dynamics
