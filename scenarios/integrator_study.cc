#include "scenarios/integrator_study.h"

#include <algorithm>
#include <cctype>
#include <chrono>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <limits>
#include <sstream>
#include <stdexcept>

#include "dynamics/memory_sink.h"
#include "dynamics/simulation.h"
#include "scenarios/models.h"
#include "scenarios/run_folder.h"

namespace fetalsim::scenarios {

namespace {

const double kNaN = std::numeric_limits<double>::quiet_NaN();

std::string num(double x) {
  char b[32];
  std::snprintf(b, sizeof b, "%.6g", x);
  return b;
}
std::string exact(double x) {
  if (std::isnan(x)) return "";
  char b[32];
  std::snprintf(b, sizeof b, "%.17g", x);
  return b;
}

std::string trim(const std::string& s) {
  const auto a = s.find_first_not_of(" \t");
  if (a == std::string::npos) return "";
  return s.substr(a, s.find_last_not_of(" \t") - a + 1);
}

std::string keyOf(const std::string& assignment) { return trim(assignment.substr(0, assignment.find('='))); }

// Apply "key=value" assignments to sc; `origin` names them in messages.
void apply(Scenario& sc, const std::vector<std::string>& assignments, const std::string& origin) {
  for (const auto& a : assignments) {
    const auto eq = a.find('=');
    if (eq == std::string::npos || eq == 0) throw InputError(origin + ": '" + a + "': expected key=value");
    sc.setText(trim(a.substr(0, eq)), trim(a.substr(eq + 1)), origin);
  }
}

bool setsKey(const std::vector<std::string>& assignments, const std::string& key) {
  for (const auto& a : assignments)
    if (keyOf(a) == key) return true;
  return false;
}

std::string joined(const std::vector<std::string>& v, const char* sep = " ") {
  std::string s;
  for (const auto& x : v) s += (s.empty() ? "" : sep) + x;
  return s;
}

// A label goes into file names (statistics mode) and CSV cells: letters, digits, _ . - only.
void checkLabel(const std::string& label, const std::string& config) {
  if (label.empty()) throw InputError("--config '" + config + "': expected 'label: key=value ...' (the label is empty)");
  for (const char c : label)
    if (!(std::isalnum(static_cast<unsigned char>(c)) || c == '_' || c == '-' || c == '.'))
      throw InputError("--config '" + config + "': the label '" + label +
                       "' may hold only letters, digits, '_', '-' and '.'");
}

}  // namespace

// The method families. One line per family: name, keys, fixed step.
const std::vector<MethodFamily>& methodFamilies() {
  static const std::vector<MethodFamily> families = {
      {"adams_fixed_point", "solver.method=adams solver.iteration=fixed_point", false},
      {"adams_newton_spgmr", "solver.method=adams solver.iteration=newton solver.linear_solver=spgmr", false},
      {"adams_newton_block", "solver.method=adams solver.iteration=newton solver.linear_solver=block", false},
      {"bdf_newton_spgmr", "solver.method=bdf solver.iteration=newton solver.linear_solver=spgmr", false},
      {"bdf_newton_dense", "solver.method=bdf solver.iteration=newton solver.linear_solver=dense", false},
      {"bdf_newton_block", "solver.method=bdf solver.iteration=newton solver.linear_solver=block", false},
      {"adams_newton_structured", "solver.method=adams solver.iteration=newton solver.linear_solver=structured", false},
      {"bdf_newton_structured", "solver.method=bdf solver.iteration=newton solver.linear_solver=structured", false},
      {"bdf_newton_spgmr_structured",
       "solver.method=bdf solver.iteration=newton solver.linear_solver=spgmr solver.preconditioner=structured", false},
      {"rk_merson", "solver.method=rk_merson", false},
      {"cpodes_bdf", "solver.method=cpodes_bdf", false},
      {"cpodes_adams", "solver.method=cpodes_adams", false},
      {"semi_implicit_euler", "solver.method=semi_implicit_euler", true},
  };
  return families;
}

bool familyAvailable(const MethodFamily& f) {
  if (f.fixed_step && !findKey("solver.fixed_step")) return false;
  for (const auto& a : splitAssignments(f.keys)) {
    const KeySpec* k = findKey(keyOf(a));
    if (!k) return false;
    const std::string value = trim(a.substr(a.find('=') + 1));
    if (!k->choices.empty() && std::find(k->choices.begin(), k->choices.end(), value) == k->choices.end()) return false;
  }
  return true;
}

std::vector<std::string> splitAssignments(const std::string& text) {
  std::vector<std::string> out;
  std::istringstream is(text);
  std::string w;
  while (is >> w) out.push_back(w);
  return out;
}

StateError stateError(const std::vector<double>& y, const std::vector<double>& y_ref,
                      const std::vector<dynamics::Slice>& slices) {
  if (y.size() != y_ref.size()) throw std::invalid_argument("stateError: states of different sizes");
  StateError e;
  for (const auto& s : slices) {
    if (s.offset + s.size > y.size()) throw std::invalid_argument("stateError: a slice beyond the state");
    double m = 0;
    for (std::size_t i = s.offset; i < s.offset + s.size; ++i) m = std::max(m, std::abs(y[i] - y_ref[i]));
    e.slice_max.push_back(m);
  }
  double sum = 0;
  for (std::size_t i = 0; i < y.size(); ++i) {
    const double r = (y[i] - y_ref[i]) / (1e-6 + std::abs(y_ref[i]));
    sum += r * r;
  }
  e.weighted_rms = y.empty() ? 0.0 : std::sqrt(sum / static_cast<double>(y.size()));
  return e;
}

double maxPointDistance(const std::vector<double>& p, const std::vector<double>& p_ref) {
  if (p.size() != p_ref.size() || p.size() % 3 != 0) throw std::invalid_argument("maxPointDistance: mismatched lists");
  double m = 0;
  for (std::size_t i = 0; i < p.size(); i += 3)
    m = std::max(m, std::hypot(p[i] - p_ref[i], p[i + 1] - p_ref[i + 1], p[i + 2] - p_ref[i + 2]));
  return m;
}

const char* defaultReference() {
  return "solver.method=adams solver.iteration=newton solver.linear_solver=dense solver.rtol=1e-12 solver.atol=1e-14";
}

std::vector<StudyConfig> studyConfigs(const Scenario& base, const StudyOptions& opt,
                                      std::vector<std::string>* skipped) {
  if (!(opt.horizon > 0) || !std::isfinite(opt.horizon))
    throw InputError("--horizon " + num(opt.horizon) + ": must be a positive number of seconds");
  if (opt.repeats < 1) throw InputError("--repeats " + std::to_string(opt.repeats) + ": must be at least 1");
  {
    Scenario check = base;
    for (double r : opt.rtols) check.setValue("solver.rtol", r, "--rtols");
    for (double h : opt.steps)
      if (!(h > 0) || !std::isfinite(h) || h > opt.horizon)
        throw InputError("--steps " + num(h) + ": a fixed step must be > 0 and at most the horizon");
  }
  const auto& fams = methodFamilies();
  std::vector<const MethodFamily*> chosen;
  if (opt.methods.empty()) {
    // Every family, unless the study is of the user's own configurations alone.
    if (opt.configs.empty())
      for (const auto& f : fams) chosen.push_back(&f);
  } else {
    for (const auto& m : opt.methods) {
      auto it = std::find_if(fams.begin(), fams.end(), [&](const MethodFamily& f) { return f.name == m; });
      if (it == fams.end()) {
        std::string known;
        for (const auto& f : fams) known += (known.empty() ? "" : ", ") + f.name;
        throw InputError("--methods: unknown method family '" + m + "' (the families: " + known + ")");
      }
      chosen.push_back(&*it);
    }
  }
  std::vector<StudyConfig> out;
  std::vector<std::string> absent;
  for (const MethodFamily* f : chosen) {
    if (!familyAvailable(*f)) {
      absent.push_back(f->name);
      if (skipped) skipped->push_back(f->name);
      continue;
    }
    const auto keys = splitAssignments(f->keys);
    if (f->fixed_step) {
      for (double h : opt.steps) out.push_back({f->name + "_h" + num(h), f->name, keys, 0, 0, h});
    } else {
      for (double r : opt.rtols) out.push_back({f->name + "_rtol" + num(r), f->name, keys, r, 0, 0});
    }
  }
  for (const auto& text : opt.configs) {
    const auto colon = text.find(':');
    if (colon == std::string::npos) throw InputError("--config '" + text + "': expected 'label: key=value ...'");
    const std::string label = trim(text.substr(0, colon));
    checkLabel(label, text);
    StudyConfig c{label, label, splitAssignments(text.substr(colon + 1)), 0, 0, 0};
    // Every key and value through the schema's checks, now (exit 2 before any run).
    Scenario check = base;
    apply(check, c.keys, "--config '" + label + "'");
    const bool own_tolerance = setsKey(c.keys, "solver.rtol") || setsKey(c.keys, "solver.fixed_step");
    if (own_tolerance) {
      out.push_back(c);
    } else {
      for (double r : opt.rtols) {
        StudyConfig cr = c;
        cr.label = label + "_rtol" + num(r);
        cr.rtol = r;
        out.push_back(cr);
      }
    }
  }
  if (out.empty()) {
    throw InputError("--methods: this build has none of the families given (" + joined(absent, ", ") +
                     ": their keys or values are not in the schema, `fetalsim keys`) and no --config");
  }
  for (std::size_t i = 0; i < out.size(); ++i)
    for (std::size_t j = 0; j < i; ++j)
      if (out[i].label == out[j].label) throw InputError("--config: the label '" + out[i].label + "' is used twice");
  return out;
}

Scenario configScenario(const Scenario& base, const StudyConfig& c, const StudyOptions& opt) {
  Scenario sc = base;
  apply(sc, c.keys, "--config '" + c.family + "'");
  if (c.rtol > 0) sc.setValue("solver.rtol", c.rtol, "--rtols");
  if (c.fixed_step > 0) sc.setValue("solver.fixed_step", c.fixed_step, "--steps");
  const bool atol_given = setsKey(opt.sets, "solver.atol") || setsKey(c.keys, "solver.atol");
  const bool atol_scale = findKey("solver.atol_scale") && sc.number("solver.atol_scale") > 0;
  if (c.atol > 0)
    sc.setValue("solver.atol", c.atol, "study");
  else if (c.rtol > 0 && !atol_given && !atol_scale)
    sc.setValue("solver.atol", c.rtol * 1e-2, "study");
  sc.setValue("run.duration", opt.horizon, "--horizon");
  sc.setValue("output.checkpoint_interval", 0.0, "study");
  return sc;
}

namespace {

// One configuration, `repeats` times: the wall time of Simulation::run (the minimum), the
// counters and what the run leaves at the horizon. Never throws: a failure is recorded.
StudyRun runOne(const StudyConfig& c, const Scenario& sc, int repeats) {
  StudyRun r;
  r.config = c;
  // The tolerances the run used (a --config that sets its own rtol or atol included).
  if (c.fixed_step == 0) {
    r.config.rtol = sc.number("solver.rtol");
    r.config.atol = sc.number("solver.atol");
  }
  try {
    CompiledModel cm = compile(sc);
    const dynamics::Engine& e = *cm.engine;
    // Nothing is sampled during the run: the observables come from the final state, so that
    // the wall time is the integration's.
    dynamics::RunSettings settings = cm.settings;
    for (auto& s : settings.sampling) s.rate = 0;
    const auto& groups = e.outputGroups();
    long g_energy = -1, g_sites = -1;
    for (std::size_t g = 0; g < groups.size(); ++g) {
      if (groups[g].name == "energy") g_energy = static_cast<long>(g);
      if (groups[g].name == "sites") g_sites = static_cast<long>(g);
    }
    dynamics::Workspace ws = e.makeWorkspace();
    std::vector<double> row;
    for (int k = 0; k < repeats; ++k) {
      dynamics::Simulation sim(e, settings, cm.seed);
      dynamics::MemorySink sink(groups);
      sim.start();
      if (g_energy >= 0 && k == 0) {
        row.assign(groups[g_energy].width(), 0.0);
        e.sample(g_energy, sim.t(), sim.y().data(), sim.history(), sim.discrete().data(), ws, row.data());
        r.obs.energy0 = row[groups[g_energy].findColumn("total")];
      }
      const auto t0 = std::chrono::steady_clock::now();
      sim.run(sink, "");
      const double wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
      r.wall_s = k == 0 ? wall : std::min(r.wall_s, wall);
      if (k + 1 < repeats) continue;
      r.stats = sim.stats();
      r.obs.t = sim.t();
      r.obs.y = sim.y();
      for (std::size_t b = 0; b < e.numBlocks(); ++b) {
        const dynamics::Slice s = e.stepStateSlice(b);
        r.obs.step_states.insert(r.obs.step_states.end(), sim.discrete().begin() + s.offset,
                                 sim.discrete().begin() + s.offset + s.size);
      }
      if (g_energy >= 0) {
        row.assign(groups[g_energy].width(), 0.0);
        e.sample(g_energy, sim.t(), sim.y().data(), sim.history(), sim.discrete().data(), ws, row.data());
        r.obs.energy = row[groups[g_energy].findColumn("total")];
        r.obs.has_energy = true;
      }
      if (g_sites >= 0) {
        row.assign(groups[g_sites].width(), 0.0);
        e.sample(g_sites, sim.t(), sim.y().data(), sim.history(), sim.discrete().data(), ws, row.data());
        for (std::size_t i = 0; i + 9 <= row.size(); i += 9) r.obs.sites.insert(r.obs.sites.end(), row.begin() + i, row.begin() + i + 3);
      }
    }
    if (!(std::abs(r.obs.t - sc.number("run.duration")) <= 1e-12 * std::max(1.0, r.obs.t)))
      throw std::runtime_error("the run ended at t = " + exact(r.obs.t) + " s, not at the horizon");
    r.ok = true;
  } catch (const std::exception& ex) {
    r.ok = false;
    r.message = ex.what();
  }
  return r;
}

std::vector<double> stepMax(const StudyResult& res, const Observables& a, const Observables& b,
                            const dynamics::Engine* e) {
  (void)res;
  std::vector<double> out;
  if (!e) return out;
  std::size_t off = 0;
  for (std::size_t i = 0; i < e->numBlocks(); ++i) {
    const std::size_t n = e->stepStateSlice(i).size;
    if (n == 0) continue;
    double m = 0;
    for (std::size_t k = off; k < off + n; ++k) m = std::max(m, std::abs(a.step_states[k] - b.step_states[k]));
    out.push_back(m);
    off += n;
  }
  return out;
}

void compareTo(StudyRun& r, const StudyRun& ref, const std::vector<dynamics::Slice>& slices,
               const dynamics::Engine& e, const StudyResult& res) {
  r.state = stateError(r.obs.y, ref.obs.y, slices);
  r.step_max = stepMax(res, r.obs, ref.obs, &e);
  r.sites_err = ref.obs.sites.empty() ? kNaN : maxPointDistance(r.obs.sites, ref.obs.sites);
  r.energy_err = ref.obs.has_energy ? std::abs(r.obs.energy - ref.obs.energy) : kNaN;
}

}  // namespace

StudyResult runStudy(const Scenario& base, const StudyOptions& opt, std::FILE* log) {
  StudyResult res;
  res.scenario = base.origin();
  res.horizon = opt.horizon;
  std::vector<StudyConfig> configs = studyConfigs(base, opt, &res.skipped);
  for (const auto& s : res.skipped)
    std::fprintf(log, "study: note: this build has no method family '%s' (its keys are not in the schema): skipped\n",
                 s.c_str());

  // The reference, at its tolerances and at half of them.
  res.reference_keys = opt.reference.empty() ? defaultReference() : opt.reference;
  StudyConfig ref{"reference", "reference", splitAssignments(res.reference_keys), 0, 0, 0};
  {
    Scenario check = base;
    apply(check, ref.keys, "--reference");
    // Its rtol as the study's, so that atol follows the rule of the other runs.
    if (setsKey(ref.keys, "solver.rtol")) ref.rtol = check.number("solver.rtol");
  }
  Scenario ref_sc = configScenario(base, ref, opt);
  // A reference without its own rtol: 1e-12 and atol = rtol·1e-2 (the rule of the other runs).
  if (!setsKey(ref.keys, "solver.rtol")) {
    ref.rtol = 1e-12;
    ref_sc = configScenario(base, ref, opt);
  }
  const double ref_rtol = ref_sc.number("solver.rtol"), ref_atol = ref_sc.number("solver.atol");
  ref.rtol = ref_rtol;
  ref.atol = ref_atol;
  StudyConfig half = ref;
  half.label = "reference_half";
  half.rtol = ref_rtol / 2;
  half.atol = ref_atol / 2;
  Scenario half_sc = ref_sc;
  half_sc.setValue("solver.rtol", half.rtol, "--reference");
  half_sc.setValue("solver.atol", half.atol, "--reference");
  // The slices' names and the engine, from one compile.
  CompiledModel cm = compile(ref_sc);
  const dynamics::Engine& e = *cm.engine;
  std::vector<dynamics::Slice> slices;
  if (e.hasMultibody()) {
    slices.push_back(e.qSlice());
    slices.push_back(e.uSlice());
    res.slice_names = {"q", "u"};
  }
  for (std::size_t b = 0; b < e.numBlocks(); ++b) {
    slices.push_back(e.blockSlice(b));
    res.slice_names.push_back(e.block(b).name());
    if (e.stepStateSlice(b).size > 0) res.step_names.push_back(e.block(b).name());
  }

  std::fprintf(log, "study: reference (%s) at rtol %g, atol %g and at half of them\n", res.reference_keys.c_str(),
               ref_rtol, ref_atol);
  res.reference = runOne(ref, ref_sc, opt.repeats);
  if (!res.reference.ok) throw std::runtime_error("the reference run failed: " + res.reference.message);
  res.reference_half = runOne(half, half_sc, 1);
  if (!res.reference_half.ok) throw std::runtime_error("the reference run at half its tolerances failed: " + res.reference_half.message);
  const StudyRun& R = res.reference;
  res.has_sites = !R.obs.sites.empty();
  res.has_energy = R.obs.has_energy;
  compareTo(res.reference_half, R, slices, e, res);
  res.ref_state = res.reference_half.state;
  res.ref_step_max = res.reference_half.step_max;
  res.ref_sites = res.reference_half.sites_err;
  res.ref_energy = res.reference_half.energy_err;
  res.ref_energy_drift = res.has_energy ? R.obs.energy - R.obs.energy0 : kNaN;
  compareTo(res.reference, R, slices, e, res);  // zeros, for the table
  std::fprintf(log, "study: reference error estimate: state RMS %.3g%s%s\n", res.ref_state.weighted_rms,
               res.has_sites ? (", sites " + num(res.ref_sites) + " m").c_str() : "",
               res.has_energy ? (", energy " + num(res.ref_energy) + " J").c_str() : "");

  for (const auto& c : configs) {
    const Scenario sc = configScenario(base, c, opt);
    StudyRun r = runOne(c, sc, opt.repeats);
    if (r.ok && r.obs.y.size() != R.obs.y.size()) {
      r.ok = false;
      r.message = "its state has " + std::to_string(r.obs.y.size()) + " values, the reference's " +
                  std::to_string(R.obs.y.size()) + " (a key that changes the model)";
    } else if (r.ok && r.obs.step_states.size() != R.obs.step_states.size()) {
      r.ok = false;
      r.message = "its between-step states differ in number from the reference's (a key that changes the model)";
    }
    if (r.ok) {
      compareTo(r, R, slices, e, res);
      // Errors the reference cannot resolve: below 10x its own error estimate.
      std::vector<std::string> unresolved;
      if (r.state.weighted_rms < 10 * res.ref_state.weighted_rms) unresolved.push_back("state");
      if (res.has_sites && r.sites_err < 10 * res.ref_sites) unresolved.push_back("sites");
      if (res.has_energy && r.energy_err < 10 * res.ref_energy) unresolved.push_back("energy");
      if (!unresolved.empty()) {
        r.notes = "error not resolved (" + joined(unresolved, "/") + " below 10x the reference's estimate)";
        std::fprintf(log, "study: warning: %s: %s\n", c.label.c_str(), r.notes.c_str());
      }
      std::fprintf(log, "study: %-34s %9.4f s  %8ld steps  state RMS %.3g\n", c.label.c_str(), r.wall_s, r.stats.steps,
                   r.state.weighted_rms);
    } else {
      r.state.weighted_rms = kNaN;
      r.sites_err = r.energy_err = kNaN;
      std::fprintf(log, "study: %-34s failed: %s\n", c.label.c_str(), r.message.c_str());
    }
    res.runs.push_back(std::move(r));
  }
  return res;
}

namespace {
std::string csvCell(const std::string& s);
}

int runStatisticsRuns(const Scenario& base, const StudyOptions& opt, const std::vector<std::string>& seeds,
                      const std::string& dir, std::FILE* log) {
  if (seeds.empty()) throw InputError("--seeds: the statistics mode needs at least one seed");
  std::vector<std::string> skipped;
  std::vector<StudyConfig> configs = studyConfigs(base, opt, &skipped);
  for (const auto& s : skipped)
    std::fprintf(log, "study: note: this build has no method family '%s' (its keys are not in the schema): skipped\n",
                 s.c_str());
  // Long runs: the default reference is Adams, Newton, SPGMR at a tenth of the tightest
  // --rtols value (rtol 1e-12, or a dense Jacobian of the one-joint model, over 100 s would
  // take hours: measured 14 s per simulated second for the dense one at rtol 1e-7).
  StudyConfig ref{"reference", "reference",
                  splitAssignments(opt.reference.empty() ? "solver.method=adams solver.iteration=newton solver.linear_solver=spgmr"
                                                         : opt.reference),
                  0, 0, 0};
  {
    Scenario check = base;
    apply(check, ref.keys, "--reference");
    if (setsKey(ref.keys, "solver.rtol")) ref.rtol = check.number("solver.rtol");
  }
  if (!setsKey(ref.keys, "solver.rtol"))
    ref.rtol = opt.rtols.empty() ? 1e-9 : *std::min_element(opt.rtols.begin(), opt.rtols.end()) / 10;
  configs.insert(configs.begin(), ref);
  std::vector<std::string> checked;
  for (const auto& s : seeds) {
    Scenario check = base;
    check.setText("run.seed", s, "--seeds");
    checked.push_back(std::to_string(check.integer("run.seed")));
  }
  std::filesystem::create_directories(dir + "/runs");
  std::ofstream os(dir + "/runs.csv");
  if (!os) throw std::runtime_error("cannot write " + dir + "/runs.csv");
  os << "label,family,rtol,atol,fixed_step,seed,folder,status,wall_s\n";
  int failed = 0;
  RunOptions ro;
  ro.progress = false;
  for (const auto& c : configs) {
    for (const auto& seed : checked) {
      Scenario sc = configScenario(base, c, opt);
      sc.setText("run.seed", seed, "--seeds");
      const std::string folder = "runs/" + c.label + "_s" + seed;
      ro.command_line = "fetalsim study integrators --statistics (" + c.label + ", seed " + seed + ")";
      std::fprintf(log, "study: %s, seed %s: running %g s into %s/%s\n", c.label.c_str(), seed.c_str(), opt.horizon,
                   dir.c_str(), folder.c_str());
      std::fflush(log);
      const auto t0 = std::chrono::steady_clock::now();
      int rc = 1;
      try {
        rc = runInto(sc, dir + "/" + folder, ro);
      } catch (const std::exception& e) {
        std::fprintf(log, "study: %s, seed %s failed: %s\n", c.label.c_str(), seed.c_str(), e.what());
      }
      const double wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
      failed += rc != 0;
      os << csvCell(c.label) << ',' << csvCell(c.family) << ',' << (c.rtol > 0 ? exact(c.rtol) : "") << ','
         << (sc.number("solver.atol") > 0 && c.fixed_step == 0 ? exact(sc.number("solver.atol")) : "") << ','
         << (c.fixed_step > 0 ? exact(c.fixed_step) : "") << ',' << seed << ',' << csvCell(folder) << ','
         << (rc == 0 ? "ok" : "failed") << ',' << exact(wall) << '\n';
      os.flush();
    }
  }
  if (!os) throw std::runtime_error("cannot write " + dir + "/runs.csv");
  return failed;
}

namespace {

std::string csvCell(const std::string& s) {
  if (s.find_first_of(",\"\n\r") == std::string::npos) return s;
  std::string q = "\"";
  for (char c : s) {
    if (c == '"') q += '"';
    q += (c == '\n' || c == '\r') ? ' ' : c;
  }
  return q + "\"";
}

std::string jsonString(const std::string& s) {
  std::string q = "\"";
  for (char c : s) {
    if (c == '"' || c == '\\') {
      q += '\\';
      q += c;
    } else if (static_cast<unsigned char>(c) < 0x20) {
      char b[8];
      std::snprintf(b, sizeof b, "\\u%04x", c);
      q += b;
    } else {
      q += c;
    }
  }
  return q + "\"";
}
std::string jsonNumber(double x) { return std::isfinite(x) ? exact(x) : "null"; }

void csvRow(std::ostream& os, const StudyResult& res, const StudyRun& r) {
  const auto& c = r.config;
  auto n = [&](double x) { return r.ok ? exact(x) : std::string(); };
  auto counter = [&](long x) { return r.ok ? std::to_string(x) : std::string(); };
  os << csvCell(c.label) << ',' << csvCell(c.family) << ',' << csvCell(joined(c.keys)) << ','
     << (c.rtol > 0 ? exact(c.rtol) : "") << ',' << (c.atol > 0 ? exact(c.atol) : "") << ','
     << (c.fixed_step > 0 ? exact(c.fixed_step) : "") << ',' << n(r.wall_s) << ',' << counter(r.stats.steps) << ','
     << counter(r.stats.rhs_evals) << ',' << counter(r.stats.error_test_fails) << ','
     << counter(r.stats.nonlin_iters) << ',' << counter(r.stats.nonlin_conv_fails) << ','
     << counter(r.stats.lin_iters) << ',' << counter(r.stats.jac_evals) << ',' << n(r.state.weighted_rms);
  for (std::size_t i = 0; i < res.slice_names.size(); ++i)
    os << ',' << (r.ok && i < r.state.slice_max.size() ? exact(r.state.slice_max[i]) : "");
  for (std::size_t i = 0; i < res.step_names.size(); ++i)
    os << ',' << (r.ok && i < r.step_max.size() ? exact(r.step_max[i]) : "");
  if (res.has_sites) os << ',' << n(r.sites_err);
  if (res.has_energy) os << ',' << n(r.energy_err) << ',' << n(r.obs.energy - r.obs.energy0);
  os << ',' << (r.ok ? "ok" : "failed") << ',' << csvCell(r.message) << ',' << csvCell(r.notes) << '\n';
}

}  // namespace

void writeStudy(const StudyResult& res, const std::string& dir) {
  {
    std::ofstream os(dir + "/study.csv");
    if (!os) throw std::runtime_error("cannot write " + dir + "/study.csv");
    os << "# fetalsim study integrators: scenario " << res.scenario << ", horizon " << exact(res.horizon)
       << " s, reference '" << res.reference_keys << "', reference error estimate (state RMS) "
       << exact(res.ref_state.weighted_rms) << "\n";
    os << "label,family,method_keys,rtol,atol,fixed_step,wall_s,steps,rhs_evals,error_test_fails,nonlin_iters,"
          "nonlin_conv_fails,lin_iters,jac_evals,err_state_rms";
    for (const auto& s : res.slice_names) os << ",err_max_" << s;
    for (const auto& s : res.step_names) os << ",err_step_" << s;
    if (res.has_sites) os << ",err_sites_m";
    if (res.has_energy) os << ",err_energy_J,energy_drift_J";
    os << ",status,message,notes\n";
    // The reference's own error estimate as a row: its half-tolerance run against it.
    StudyRun half = res.reference_half;
    half.notes = "the reference's error estimate (reference at half its tolerances)";
    csvRow(os, res, res.reference);
    csvRow(os, res, half);
    for (const auto& r : res.runs) csvRow(os, res, r);
    if (!os) throw std::runtime_error("cannot write " + dir + "/study.csv");
  }
  std::ofstream js(dir + "/study.json");
  js << "{\n  \"scenario\": " << jsonString(res.scenario) << ",\n  \"horizon_s\": " << jsonNumber(res.horizon)
     << ",\n  \"reference_keys\": " << jsonString(res.reference_keys)
     << ",\n  \"reference_rtol\": " << jsonNumber(res.reference.config.rtol)
     << ",\n  \"reference_atol\": " << jsonNumber(res.reference.config.atol)
     << ",\n  \"reference_wall_s\": " << jsonNumber(res.reference.wall_s)
     << ",\n  \"reference_error\": {\"state_rms\": " << jsonNumber(res.ref_state.weighted_rms)
     << ", \"sites_m\": " << jsonNumber(res.has_sites ? res.ref_sites : kNaN)
     << ", \"energy_J\": " << jsonNumber(res.has_energy ? res.ref_energy : kNaN) << "},\n  \"reference_energy_drift_J\": "
     << jsonNumber(res.ref_energy_drift) << ",\n  \"skipped_families\": [";
  for (std::size_t i = 0; i < res.skipped.size(); ++i) js << (i ? ", " : "") << jsonString(res.skipped[i]);
  js << "],\n  \"families\": [";
  std::vector<std::string> fams;
  for (const auto& r : res.runs)
    if (std::find(fams.begin(), fams.end(), r.config.family) == fams.end()) fams.push_back(r.config.family);
  for (std::size_t i = 0; i < fams.size(); ++i) js << (i ? ", " : "") << jsonString(fams[i]);
  js << "]\n}\n";
  if (!js) throw std::runtime_error("cannot write " + dir + "/study.json");
}

void printStudy(const StudyResult& res, std::FILE* out) {
  std::fprintf(out, "scenario %s, horizon %g s\nreference: %s (rtol %g, atol %g)\n", res.scenario.c_str(), res.horizon,
               res.reference_keys.c_str(), res.reference.config.rtol, res.reference.config.atol);
  std::fprintf(out, "reference error estimate: state RMS %.3g", res.ref_state.weighted_rms);
  if (res.has_sites) std::fprintf(out, ", sites %.3g m", res.ref_sites);
  if (res.has_energy) std::fprintf(out, ", energy %.3g J (reference energy drift E(T)-E(0) %.3g J)", res.ref_energy, res.ref_energy_drift);
  std::fprintf(out, "\n\n%-36s %10s %9s %10s %9s %10s", "configuration", "wall [s]", "steps", "RHS evals", "err fails",
               "state RMS");
  if (res.has_sites) std::fprintf(out, " %10s", "sites [m]");
  if (res.has_energy) std::fprintf(out, " %10s", "energy [J]");
  std::fprintf(out, "  notes\n");
  for (const auto& r : res.runs) {
    if (!r.ok) {
      std::fprintf(out, "%-36s failed: %s\n", r.config.label.c_str(), r.message.c_str());
      continue;
    }
    std::fprintf(out, "%-36s %10.4f %9ld %10ld %9ld %10.3g", r.config.label.c_str(), r.wall_s, r.stats.steps,
                 r.stats.rhs_evals, r.stats.error_test_fails, r.state.weighted_rms);
    if (res.has_sites) std::fprintf(out, " %10.3g", r.sites_err);
    if (res.has_energy) std::fprintf(out, " %10.3g", r.energy_err);
    std::fprintf(out, "  %s\n", r.notes.c_str());
  }
}

}  // namespace fetalsim::scenarios
