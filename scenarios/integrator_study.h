#pragma once
// `fetalsim study integrators`: run one scenario with several integration methods and
// tolerances, in process, from the same initial state, and measure each run's cost (wall time,
// CVODE's counters) and its error at the horizon against a reference run (the state per block,
// the between-step states, the sites' positions, the energy). docs/choices.md, "Integrator
// studies", gives the norms and the reference rule.

#include <cstdio>
#include <string>
#include <vector>

#include "dynamics/cvode_driver.h"
#include "dynamics/engine.h"
#include "scenarios/scenario.h"

namespace fetalsim::scenarios {

/// A method family: the scenario keys that select it. The table (methodFamilies()) is the one
/// place to add a family; a family whose keys or values the build's key schema does not know
/// is skipped.
struct MethodFamily {
  std::string name;
  std::string keys;         ///< "key=value key=value"
  bool fixed_step = false;  ///< run at each --steps value (key solver.fixed_step), not at each rtol
};
const std::vector<MethodFamily>& methodFamilies();
/// Whether this build's key schema accepts every key and value of `f` (and solver.fixed_step
/// for a fixed-step family).
bool familyAvailable(const MethodFamily& f);

/// "key=value key=value" → the assignments (whitespace separated).
std::vector<std::string> splitAssignments(const std::string& text);

/// Errors of a state against a reference state, per slice (max |y - y_ref| over the slice)
/// and overall: the RMS of (y - y_ref) / (1e-6 + |y_ref|) over every component.
struct StateError {
  std::vector<double> slice_max;
  double weighted_rms = 0;
};
StateError stateError(const std::vector<double>& y, const std::vector<double>& y_ref,
                      const std::vector<dynamics::Slice>& slices);
/// Largest Euclidean distance between corresponding 3-vectors of two position lists (x, y, z per site).
double maxPointDistance(const std::vector<double>& p, const std::vector<double>& p_ref);

/// One configuration of the study: a label, its family (a method family or a --config label)
/// and every key it sets (family, config, tolerances).
struct StudyConfig {
  std::string label;
  std::string family;
  std::vector<std::string> keys;  ///< method keys (family and --config), without rtol/atol/fixed_step
  double rtol = 0;                ///< 0: not set by the study (fixed step)
  double atol = 0;                ///< 0: not set by the study (a given atol or atol_scale)
  double fixed_step = 0;          ///< 0: adaptive
};

/// What a run leaves at the horizon.
struct Observables {
  double t = 0;
  std::vector<double> y;
  std::vector<double> step_states;  ///< every block's between-step states, block after block
  std::vector<double> sites;        ///< px, py, pz per site (empty without sites)
  double energy = 0, energy0 = 0;   ///< total energy at the horizon and at t = 0
  bool has_energy = false;
};

struct StudyRun {
  StudyConfig config;
  bool ok = false;
  std::string message;  ///< the failure
  double wall_s = 0;    ///< Simulation::run, the minimum over the repeats
  dynamics::SolverStats stats;
  Observables obs;
  // Errors against the reference (NaN when absent or failed).
  StateError state;
  std::vector<double> step_max;  ///< per block with between-step states
  double sites_err = 0, energy_err = 0;
  std::string notes;
};

struct StudyOptions {
  double horizon = 0.5;
  std::vector<double> rtols{1e-4, 1e-5, 1e-6, 1e-7, 1e-8};
  std::vector<double> steps{1e-3, 5e-4, 2e-4, 1e-4};
  std::vector<std::string> methods;  ///< empty: every family the build knows
  std::vector<std::string> configs;  ///< "label: key=value ..."
  std::vector<std::string> sets;     ///< --set, applied to every run
  int repeats = 1;
  std::string reference;             ///< "key=value ..."; empty: the default reference
};

/// The default reference: Adams, Newton, dense at rtol 1e-12, atol 1e-14 (docs/choices.md).
const char* defaultReference();

struct StudyResult {
  std::string scenario;
  double horizon = 0;
  std::string reference_keys;
  StudyRun reference, reference_half;  ///< at the reference's tolerances and at half of them
  // The reference's own error estimate: reference against reference_half.
  StateError ref_state;
  std::vector<double> ref_step_max;
  double ref_sites = 0, ref_energy = 0;
  double ref_energy_drift = 0;  ///< E(T) - E(0) of the reference
  std::vector<std::string> slice_names;  ///< q, u, then the blocks (names of StateError::slice_max)
  std::vector<std::string> step_names;   ///< blocks with between-step states
  bool has_sites = false, has_energy = false;
  std::vector<StudyRun> runs;
  std::vector<std::string> skipped;  ///< families the build does not have
};

/// The configurations the options ask for, checked (InputError naming the option and value:
/// an unknown family, a malformed --config, a key or value the schema refuses).
std::vector<StudyConfig> studyConfigs(const Scenario& base, const StudyOptions& opt,
                                      std::vector<std::string>* skipped);

/// The scenario a configuration runs: `base` (the file with --set applied), then the config's
/// keys, the tolerances (atol = rtol·1e-2 unless --set or the config gives solver.atol, or a
/// solver.atol_scale > 0 is set), the horizon and no checkpoints.
Scenario configScenario(const Scenario& base, const StudyConfig& c, const StudyOptions& opt);

/// Run the study (progress lines on `log`). Throws InputError for bad options, runtime_error
/// when the reference fails.
StudyResult runStudy(const Scenario& base, const StudyOptions& opt, std::FILE* log);

/// Statistics mode: for each configuration, and the reference (label "reference"), and each
/// seed (run.seed, TOML integer text), a run folder DIR/runs/<label>_s<seed> written by
/// runInto (the scenario's sampling; checkpoints at the end only); DIR/runs.csv lists them
/// (label, family, rtol, atol, fixed_step, seed, folder, status, wall_s). Returns the number
/// of runs that failed.
int runStatisticsRuns(const Scenario& base, const StudyOptions& opt, const std::vector<std::string>& seeds,
                      const std::string& dir, std::FILE* log);

/// study.csv, study.json in `dir`; the table on `out`.
void writeStudy(const StudyResult& r, const std::string& dir);
void printStudy(const StudyResult& r, std::FILE* out);

}  // namespace fetalsim::scenarios
