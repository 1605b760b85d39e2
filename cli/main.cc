// fetalsim: the command line. Exit codes: 0 success, 1 a run failed (solver or I/O), 2 bad
// input (scenario file, key, value, folder), 3 a validation case failed.
#include <spawn.h>
#include <sys/wait.h>

#include <cerrno>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <iostream>
#include <optional>
#include <set>
#include <string>
#include <vector>

#include <CLI/CLI.hpp>

#include "dynamics/simulation.h"
#include "scenarios/integrator_study.h"
#include "scenarios/models.h"
#include "scenarios/posture_check.h"
#include "scenarios/revision.h"
#include "scenarios/run_folder.h"
#include "scenarios/scenario.h"
#include "validation/cases.h"

using namespace fetalsim;
using scenarios::InputError;
using scenarios::Scenario;

namespace {

std::string joinArgs(int argc, char** argv) {
  std::string s;
  for (int i = 0; i < argc; ++i) s += (i ? " " : "") + std::string(argv[i]);
  return s;
}

// --seed and --duration, when given, go through the keys' own checks (a value that is given is
// never taken for "not given").
Scenario loadScenario(const std::string& file, const std::vector<std::string>& sets,
                      const std::optional<std::string>& seed, const std::optional<double>& duration) {
  Scenario sc = Scenario::fromFile(file);
  for (const auto& s : sets) sc.set(s);
  // The seed as the user wrote it: an integer literal read exactly (no trip through a double),
  // refused with that text if it is out of range.
  if (seed) sc.setText("run.seed", *seed, "--seed");
  if (duration) sc.setValue("run.duration", *duration, "--duration");
  return sc;
}

extern "C" char** environ;

// Run /usr/bin/python3 with these arguments (no shell: folder names are arguments, never
// command text) and return its exit status (1 if it could not start or was killed).
int runPython(const std::vector<std::string>& args) {
  std::vector<char*> argv;
  std::string prog = "/usr/bin/python3";
  argv.push_back(prog.data());
  std::vector<std::string> copy = args;
  for (auto& a : copy) argv.push_back(a.data());
  argv.push_back(nullptr);
  std::fflush(stdout);
  std::fflush(stderr);
  pid_t pid = 0;
  const int err = posix_spawn(&pid, prog.c_str(), nullptr, nullptr, argv.data(), environ);
  if (err != 0) {
    std::fprintf(stderr, "fetalsim: error: cannot start %s: %s\n", prog.c_str(), std::strerror(err));
    return 1;
  }
  int status = 0;
  while (waitpid(pid, &status, 0) < 0) {
    if (errno != EINTR) {
      std::fprintf(stderr, "fetalsim: error: waiting for %s: %s\n", prog.c_str(), std::strerror(errno));
      return 1;
    }
  }
  if (WIFEXITED(status)) return WEXITSTATUS(status);
  std::fprintf(stderr, "fetalsim: error: %s ended by signal %d\n", prog.c_str(), WTERMSIG(status));
  return 1;
}

// A message on one line whatever it quotes (the readers already cut and escape the user text
// they quote; this keeps a message that did not on one line too).
std::string oneLine(const std::string& msg) {
  std::string out;
  for (const char c : msg) {
    if (c == '\n')
      out += "\\n";
    else if (c == '\r')
      out += "\\r";
    else
      out += c;
  }
  return out;
}

std::string exactNumber(double x) { return scenarios::formatValue(x); }

void printInfo(const Scenario& sc) {
  scenarios::CompiledModel cm = scenarios::compile(sc);
  const dynamics::Engine& e = *cm.engine;
  std::printf("scenario: %s\nmodel: %s\n", sc.origin().c_str(), cm.description.c_str());
  if (e.hasMultibody()) std::printf("bodies: %s\n", e.multibody().summary().c_str());
  std::printf("%s", cm.report.c_str());
  if (sc.text("model.kind") != "delay_equation" && !sc.text("model.file").empty())
    std::printf("%s", scenarios::selfPenetrationReport(sc.text("model.file")).c_str());
  std::printf("state: %zu values\n", e.stateSize());
  if (e.hasMultibody())
    std::printf("  %-24s offset %6zu  size %6zu\n  %-24s offset %6zu  size %6zu\n", "multibody q",
                e.qSlice().offset, e.qSlice().size, "multibody u", e.uSlice().offset, e.uSlice().size);
  for (std::size_t b = 0; b < e.numBlocks(); ++b) {
    std::printf("  %-24s offset %6zu  size %6zu", e.block(b).name().c_str(), e.blockSlice(b).offset, e.blockSlice(b).size);
    // States the block integrates itself between steps (skin sensors, spindles): not in CVODE's vector.
    if (e.stepStateSlice(b).size > 0) std::printf("  (and %zu between steps)", e.stepStateSlice(b).size);
    std::printf("\n");
  }
  std::printf("signals: %zu (%zu read with a delay)\n", e.numSignals(), e.numDelayedSignals());
  std::printf("delays:");
  if (e.delays().empty()) std::printf(" none");
  for (double d : e.delays()) std::printf(" %g s", d);
  std::printf("\n");
  const auto& s = cm.settings;
  if (e.numDelayedSignals() > 0) {
    // The history as Simulation sizes it: samples at least history_step apart (and at stops).
    const dynamics::DelayBank bank = e.makeDelayBank(
        s.history_step > 0 ? s.history_step : s.solver.max_step > 0 ? s.solver.max_step : 0.5 * e.minDelay());
    const double mb = 1e-6 * static_cast<double>(bank.capacity()) * (1 + 2 * bank.signals()) * sizeof(double);
    if (s.history_step > 0)
      std::printf("delay history: %zu columns over %g s, a sample at least every %g s (solver.history_step) and at "
                  "stops: capacity %zu samples, %.1f MB\n",
                  bank.signals(), e.maxDelay(), s.history_step, bank.capacity(), mb);
    else
      std::printf("delay history: %zu columns over %g s, a sample at every accepted step (solver.history_step = 0): "
                  "%zu samples allocated (%.1f MB), grown as the steps need\n",
                  bank.signals(), e.maxDelay(), bank.capacity(), mb);
  }
  double max_step = s.solver.max_step > 0 ? s.solver.max_step : 0.5 * e.minDelay();
  using dynamics::Method;
  const Method sm = s.solver.method;
  const char* method = sm == Method::Adams         ? "Adams"
                       : sm == Method::Bdf         ? "BDF"
                       : sm == Method::RkMerson    ? "Simbody RK-Merson"
                       : sm == Method::CpodesBdf   ? "Simbody CPodes BDF (Newton, dense)"
                       : sm == Method::CpodesAdams ? "Simbody CPodes Adams (functional iteration)"
                                                   : "semi-implicit Euler";
  std::string iteration = "fixed point";
  if (s.solver.newton()) {
    switch (s.solver.linear_solver) {
      case dynamics::LinearSolver::Dense: iteration = "Newton, dense"; break;
      case dynamics::LinearSolver::Block: iteration = "Newton, mechanics block solve"; break;
      case dynamics::LinearSolver::Structured: iteration = "Newton, structured solve"; break;
      case dynamics::LinearSolver::Spgmr:
        iteration = s.solver.precondition_block == 0 ? "Newton, SPGMR"
                    : s.solver.structured_preconditioner ? "Newton, SPGMR, structured preconditioner"
                                                         : "Newton, SPGMR, mechanics preconditioner";
        break;
    }
  }
  // The absolute tolerances as the compiler resolves them (scenarios/models.cc): one value, or
  // solver.atol_scale times each state's typical magnitude, with solver.block_atol's blocks.
  std::string atol = "atol " + exactNumber(s.solver.atol);
  if (sc.number("solver.atol_scale") > 0)
    atol = "atol " + exactNumber(sc.number("solver.atol_scale")) +
           " x each state's typical magnitude (solver.atol_scale; solver.atol unused)";
  if (!sc.text("solver.block_atol").empty()) atol += ", per block \"" + sc.text("solver.block_atol") + "\" (solver.block_atol)";
  const std::string max_step_text = max_step > 0 ? exactNumber(max_step) + " s" : "none";
  if (sm == Method::SemiImplicitEuler)
    std::printf("solver: %s, fixed step %g s\n", method, s.solver.fixed_step);
  else if (sm != Method::Adams && sm != Method::Bdf)
    std::printf("solver: %s, accuracy %g, %s, max step %s\n", method, s.solver.rtol, atol.c_str(), max_step_text.c_str());
  else
    std::printf("solver: %s (%s), rtol %g, %s, max step %s%s\n", method, iteration.c_str(), s.solver.rtol, atol.c_str(),
                max_step_text.c_str(),
                s.solver.max_order > 0 ? (", max order " + std::to_string(s.solver.max_order)).c_str() : "");
  if ((sm == Method::Adams || sm == Method::Bdf) && s.solver.newton() && s.solver.linear_solver != dynamics::LinearSolver::Dense)
    std::printf("  Newton's Jacobian: kept for up to %ld steps (solver.jacobian_max_age%s), %s columns (solver.jacobian_columns)\n",
                s.solver.jacobian_max_age > 0 ? s.solver.jacobian_max_age : 51L,
                s.solver.jacobian_max_age > 0 ? "" : " = 0: CVODE's default", sc.text("solver.jacobian_columns").c_str());
  // Where the sensors are integrated: in CVODE's vector or between its steps.
  std::string sensors;
  for (std::size_t b = 0; b < e.numBlocks(); ++b) {
    const std::string& n = e.block(b).name();
    if (n == "skin") sensors += (sensors.empty() ? "" : ", ") + std::string("skin.sensors = ") + sc.text("skin.sensors");
    if (n == "muscles") sensors += (sensors.empty() ? "" : ", ") + std::string("muscles.spindles = ") + sc.text("muscles.spindles");
  }
  if (!sensors.empty()) std::printf("sensors: %s\n", sensors.c_str());
  std::printf(
      "output groups (uncompressed bytes per simulated second; the compressed size depends on the data):\n");
  double total = 0;
  const auto& groups = e.outputGroups();
  for (std::size_t g = 0; g < groups.size(); ++g) {
    const double rate = s.sampling[g].rate, window = s.sampling[g].window;
    const double rows_per_s = rate <= 0 ? 0 : (window > 0 ? 1.0 / window : rate);
    // A row is its values plus its time stamp, 8 bytes each.
    const double bytes = rows_per_s * 8.0 * static_cast<double>(groups[g].width() + 1);
    total += bytes;
    std::string shape = std::to_string(groups[g].width()) + " columns";
    if (groups[g].isMatrixGroup()) {
      shape.clear();
      for (const auto& m : groups[g].matrices)
        shape += (shape.empty() ? "" : ", ") + m.name + " " + std::to_string(m.rows) + "x" +
                 std::to_string(m.cols);
    }
    char win[96] = "";
    if (window > 0)
      std::snprintf(win, sizeof win, groups[g].isReducer() ? ", reduced over %g s windows" : ", means over %g s", window);
    std::printf("  %-22s %-28s %8g Hz%-28s %12.0f B/s\n", groups[g].name.c_str(), shape.c_str(), rate, win, bytes);
  }
  std::printf("  total %.0f B per simulated second uncompressed, %.3g MB for this run's %g s\n", total,
              total * s.duration / 1e6, s.duration);
  // What sampling costs: the distinct sample times in one simulated second at which stages 1-6
  // (measures: the skin's pressure field) or a full evaluation (sites) run, beside the
  // integration's own evaluations; the groups read from the steps' own evaluations
  // (output.measures_from) cost none.
  const dynamics::Simulation plan(e, s, 1);
  std::set<double> sense, full;
  std::string from_steps;
  for (std::size_t g = 0; g < groups.size(); ++g) {
    const double rate = s.sampling[g].rate;
    if (rate <= 0) continue;
    if (plan.samplesFromSteps(g)) {
      from_steps += (from_steps.empty() ? "" : ", ") + groups[g].name;
      continue;
    }
    auto needs = e.sampleNeeds(g);
    if (needs == dynamics::Engine::SampleNeeds::Evaluation && plan.sitesFromDerivative())
      needs = dynamics::Engine::SampleNeeds::Kinematics;
    if (needs < dynamics::Engine::SampleNeeds::Sense) continue;
    for (std::uint64_t n = 0; static_cast<double>(n) / rate < 1.0 && n < 1000000; ++n)
      (needs == dynamics::Engine::SampleNeeds::Evaluation ? full : sense).insert(static_cast<double>(n) / rate);
  }
  std::size_t sense_only = 0;
  for (double t : sense) sense_only += full.count(t) ? 0 : 1;
  std::printf("sampling cost per simulated second: %zu full evaluations (sites), %zu evaluations of stages 1-6 (measures)\n",
              full.size(), sense_only);
  std::printf("from the steps' own evaluations (output.measures_from = %s): %s; the sites' accelerations from %s\n",
              s.measures_from_steps ? "steps" : "samples", from_steps.empty() ? "no group" : from_steps.c_str(),
              plan.sitesFromDerivative() ? "the integrator's interpolant" : "a full evaluation");
}

void printKeys() {
  std::vector<scenarios::KeySpec> keys = scenarios::keySchema();
  keys.push_back(*scenarios::outputGroupKey("output.group.rate"));
  keys.push_back(*scenarios::outputGroupKey("output.group.window"));
  for (const auto& k : scenarios::torqueKeySchema()) keys.push_back(k);
  for (const auto& k : keys) {
    std::string range;
    if (!k.choices.empty()) {
      for (const auto& c : k.choices) range += (range.empty() ? "" : "|") + c;
    } else if (std::holds_alternative<std::int64_t>(k.default_value)) {
      range = "[" + std::to_string(static_cast<long long>(k.min)) + ", " + std::to_string(static_cast<long long>(k.max)) + "]";
    } else if (std::holds_alternative<double>(k.default_value)) {
      range = std::string(k.min_open ? "(" : "[") + scenarios::formatValue(k.min) + ", " +
              scenarios::formatValue(k.max) + "]";
    } else if (std::holds_alternative<bool>(k.default_value)) {
      range = "true|false";
    } else {
      range = "a string";
    }
    std::printf("%-28s = %-10s %-22s %s%s\n", k.key.c_str(), scenarios::formatValue(k.default_value).c_str(),
                range.c_str(), k.doc.c_str(), k.unit.empty() ? "" : (" [" + k.unit + "]").c_str());
  }
}

}  // namespace

int main(int argc, char** argv) {
  // Line by line to a file or pipe too, so that a killed run's redirected log holds what it
  // printed (the output is a few lines per run; the progress line goes to stderr).
  std::setvbuf(stdout, nullptr, _IOLBF, 0);
  CLI::App app{"fetalsim: fetal neuro-musculo-skeletal simulation (Mori & Kuniyoshi 2010)"};
  app.require_subcommand(1);
  app.set_version_flag("--version", std::string("fetalsim ") + FETALSIM_VERSION + " (" + fetalsim::gitRevision() + ")");

  std::string scenario_file, out_dir, run_dir;
  std::vector<std::string> sets;
  std::string seed_text;
  double duration = 0;
  bool quiet = false;
  long abort_after = 0;
  std::vector<std::string> case_names;
  bool list_cases = false;

  CLI::App* run = app.add_subcommand("run", "run a scenario into an output folder");
  run->add_option("scenario", scenario_file, "scenario file (TOML)")->required();
  run->add_option("--out", out_dir, "output folder (default: runs/<scenario name>-seed<N>)");
  run->add_option("--set", sets, "override a key: --set solver.rtol=1e-9 (repeatable)")->allow_extra_args(false);
  CLI::Option* seed_opt = run->add_option("--seed", seed_text, "seed of the run (run.seed)");
  CLI::Option* duration_opt = run->add_option("--duration", duration, "simulated seconds (run.duration)");
  run->add_flag("--quiet", quiet, "no progress line");
  run->add_option("--abort-after-checkpoint", abort_after,
                  "testing aid: end the process abruptly half an interval after checkpoint N")
      ->group("");

  CLI::App* resume = app.add_subcommand("resume", "continue a run from its newest checkpoint");
  resume->add_option("dir", run_dir, "the run's output folder")->required();
  CLI::Option* resume_duration_opt = resume->add_option("--duration", duration, "new end time (extends the run)");
  resume->add_flag("--quiet", quiet, "no progress line");
  resume->add_option("--abort-after-checkpoint", abort_after, "testing aid")->group("");

  std::string recover_dir;
  CLI::App* recover = app.add_subcommand(
      "recover", "undo an interrupted write of a run's results.h5 (after a kill), without running");
  recover->add_option("dir", recover_dir, "the run's output folder")->required();

  CLI::App* info = app.add_subcommand("info", "describe the model a scenario builds");
  info->add_option("scenario", scenario_file, "scenario file (TOML)")->required();
  info->add_option("--set", sets, "override a key (repeatable)")->allow_extra_args(false);
  std::string skin_obj, points_csv;
  info->add_option("--skin-obj", skin_obj, "write the skins in the initial posture (ground frame) as OBJ");
  info->add_option("--points", points_csv, "write the tactile points (segment, region, face, positions) as CSV");
  bool straight = false;
  info->add_flag("--straight", straight, "--skin-obj and --points in the straight posture (every joint at zero)");

  CLI::App* validate = app.add_subcommand("validate", "run the validation cases");
  validate->add_option("cases", case_names, "case names (default: all)");
  validate->add_flag("--list", list_cases, "list the cases");

  app.add_subcommand("keys", "list every scenario key with its default and range");

  std::vector<std::string> analyze_dirs;
  double win_from = 9000, win_to = 10000;
  int bins = 24;
  std::string posture_times;
  CLI::App* analyze = app.add_subcommand(
      "analyze", "figures and tables of a run: one-joint model (M10 Fig. 8-9) or fetus (posture, contact map, touch)");
  analyze->add_option("dir", analyze_dirs, "run folder(s)")->required();
  CLI::Option* analyze_from = analyze->add_option("--from", win_from, "start of the direction window [s] (default 9000, or the run's last tenth)");
  CLI::Option* analyze_to = analyze->add_option("--to", win_to, "end of the direction window [s] (default 10000; clipped to the run's end)");
  analyze->add_option("--bins", bins, "histogram bins per axis");
  analyze->add_option("--times", posture_times, "fetus: times of the posture figure, comma-separated [s] (default: four over the run)");
  CLI::App* compare = app.add_subcommand("compare", "Jensen-Shannon divergence (bits, 0 to 1) of two one-joint runs' direction distributions");
  compare->add_option("dirs", analyze_dirs, "two run folders")->required()->expected(2);
  CLI::Option* compare_from = compare->add_option("--from", win_from, "start of the window [s] (default 9000, or the run's last tenth)");
  CLI::Option* compare_to = compare->add_option("--to", win_to, "end of the window [s] (default 10000; clipped to the run's end)");
  compare->add_option("--bins", bins, "histogram bins per axis");

  CLI::App* study = app.add_subcommand("study", "studies of the numerics of a scenario");
  study->require_subcommand(1);
  CLI::App* study_int = study->add_subcommand(
      "integrators", "cost and error at a horizon of each integration method and tolerance against a reference");
  scenarios::StudyOptions sopt;
  std::string study_out, seeds_text;
  bool study_statistics = false;
  study_int->add_option("scenario", scenario_file, "scenario file (TOML)")->required();
  study_int->add_option("--out", study_out, "output folder (created): study.csv, study.json, work_precision.png")->required();
  study_int->add_option("--horizon", sopt.horizon, "simulated seconds of each run");
  study_int->add_option("--rtols", sopt.rtols, "relative tolerances of the adaptive methods, comma-separated")->delimiter(',');
  study_int->add_option("--steps", sopt.steps, "steps of the fixed-step methods [s], comma-separated")->delimiter(',');
  study_int->add_option("--methods", sopt.methods, "method families, comma-separated (default: every one the build has, or none if --config is given)")
      ->delimiter(',');
  study_int->add_option("--config", sopt.configs, "a configuration of your own: \"label: key=value key=value\" (repeatable)")
      ->allow_extra_args(false);
  study_int->add_option("--set", sopt.sets, "override a key in every run (repeatable)")->allow_extra_args(false);
  study_int->add_option("--repeats", sopt.repeats, "wall time = the minimum over this many runs");
  study_int->add_option("--reference", sopt.reference, std::string("the reference's keys (default: \"") +
                                                           scenarios::defaultReference() + "\")");
  study_int->add_option("--seeds", seeds_text, "statistics mode: seeds, comma-separated");
  study_int->add_flag("--statistics", study_statistics, "compare the runs' statistics over the seeds instead of states");

  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    const int rc = app.exit(e);
    return rc == 0 ? 0 : 2;
  }

  try {
    scenarios::RunOptions opt;
    opt.command_line = joinArgs(argc, argv);
    opt.progress = !quiet;
    opt.abort_after_checkpoint = abort_after;
    if (*run) {
      Scenario sc = loadScenario(scenario_file, sets,
                                 seed_opt->count() ? std::optional<std::string>(seed_text) : std::nullopt,
                                 duration_opt->count() ? std::optional<double>(duration) : std::nullopt);
      if (out_dir.empty()) {
        std::string stem = std::filesystem::path(scenario_file).stem().string();
        out_dir = "runs/" + stem + "-seed" + std::to_string(sc.integer("run.seed"));
      }
      return scenarios::runInto(sc, out_dir, opt);
    }
    if (*resume) {
      if (resume_duration_opt->count()) {
        // run.duration's range (positive, finite); that it is not below the time the run has
        // reached is resumeIn's check.
        Scenario check;
        check.setValue("run.duration", duration, "--duration");
      }
      return scenarios::resumeIn(run_dir, resume_duration_opt->count() ? duration : 0.0, opt);
    }
    if (*recover) return scenarios::recoverIn(recover_dir);
    if (*study) {
      Scenario sc = loadScenario(scenario_file, sopt.sets, std::nullopt, std::nullopt);
      std::error_code ec;
      // As `run` does with a run folder: a study's folder is not written over.
      for (const char* f : {"study.csv", "study.json", "runs.csv", "runs"})
        if (std::filesystem::exists(std::filesystem::path(study_out) / f))
          throw InputError("--out '" + study_out + "': holds a study already (" + f +
                           "): give another folder, or remove this one");
      std::filesystem::create_directories(study_out, ec);
      if (ec || !std::filesystem::is_directory(study_out))
        throw InputError("--out '" + study_out + "': cannot create the folder" + (ec ? ": " + ec.message() : ""));
      if (study_statistics) {
        std::vector<std::string> seeds;
        std::string cur;
        for (const char c : seeds_text + ",") {
          if (c != ',') {
            cur += c;
          } else if (!cur.empty()) {
            seeds.push_back(cur);
            cur.clear();
          }
        }
        if (seeds.empty()) seeds = {"1", "2", "3"};
        const int failed = scenarios::runStatisticsRuns(sc, sopt, seeds, study_out, stderr);
        if (failed) std::fprintf(stderr, "study: %d run(s) failed (runs.csv)\n", failed);
        const int rc = runPython({std::string(FETALSIM_TOOLS_DIR) + "/study_statistics.py", "--", study_out});
        return rc != 0 ? rc : (failed ? 1 : 0);
      }
      const scenarios::StudyResult res = scenarios::runStudy(sc, sopt, stderr);
      scenarios::writeStudy(res, study_out);
      scenarios::printStudy(res, stdout);
      std::printf("\nstudy: %s/study.csv, %s/study.json\n", study_out.c_str(), study_out.c_str());
      return runPython({std::string(FETALSIM_TOOLS_DIR) + "/plot_study.py", "--", study_out});
    }
    if (*info) {
      const Scenario sc = loadScenario(scenario_file, sets, std::nullopt, std::nullopt);
      printInfo(sc);
      if (!skin_obj.empty() || !points_csv.empty()) scenarios::writeInitialDump(sc.text("model.file"), skin_obj, points_csv, straight);
      return 0;
    }
    if (*validate) {
      if (list_cases) {
        for (const auto& c : validation::cases()) std::printf("%-22s %s\n", c.name.c_str(), c.summary.c_str());
        return 0;
      }
      return validation::runCases(case_names, stdout) ? 0 : 3;
    }
    if (*analyze || *compare) {
      // The analyses are Python (numpy, h5py, matplotlib from Debian): run tools/analyze.py,
      // with its exit status.
      std::vector<std::string> args = {std::string(FETALSIM_TOOLS_DIR) + "/analyze.py", *analyze ? "analyze" : "compare"};
      // "--" ends the options: a folder named "-x" is a folder.
      // The window only where given: without it the analysis takes M10's or the run's last tenth.
      if (analyze_from->count() + compare_from->count() > 0) args.insert(args.end(), {"--from", exactNumber(win_from)});
      if (analyze_to->count() + compare_to->count() > 0) args.insert(args.end(), {"--to", exactNumber(win_to)});
      args.insert(args.end(), {"--bins", std::to_string(bins)});
      if (!posture_times.empty()) args.insert(args.end(), {"--times", posture_times});
      args.push_back("--");
      args.insert(args.end(), analyze_dirs.begin(), analyze_dirs.end());
      return runPython(args);
    }
    printKeys();
    return 0;
  } catch (const InputError& e) {
    std::fprintf(stderr, "fetalsim: %s\n", oneLine(e.what()).c_str());
    return 2;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "fetalsim: error: %s\n", oneLine(e.what()).c_str());
    return 1;
  }
}
