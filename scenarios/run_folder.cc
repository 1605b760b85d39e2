#include "scenarios/run_folder.h"

#include <unistd.h>

#include <chrono>
#include <cstdio>
#include <ctime>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <sstream>

#include <Eigen/Core>
#include <hdf5.h>
#include <sundials/sundials_config.h>
#include <toml++/toml.h>

#include "dynamics/checkpoint.h"
#include "scenarios/hdf5_sink.h"
#include "scenarios/revision.h"

#ifndef FETALSIM_VERSION
#define FETALSIM_VERSION "0.0.0"
#endif
#ifndef FETALSIM_SIMBODY_VERSION
#define FETALSIM_SIMBODY_VERSION "unknown"
#endif
#ifndef FETALSIM_FCL_VERSION
#define FETALSIM_FCL_VERSION "unknown"
#endif

namespace fs = std::filesystem;

namespace fetalsim::scenarios {

namespace {

void writeText(const fs::path& p, const std::string& text) {
  const fs::path tmp = p.string() + ".tmp";
  {
    std::ofstream out(tmp);
    out << text;
    if (!out) throw std::runtime_error("cannot write " + tmp.string());
  }
  fs::rename(tmp, p);
}

std::string isoTime() {
  const std::time_t now = std::time(nullptr);
  char buf[32];
  std::strftime(buf, sizeof buf, "%Y-%m-%dT%H:%M:%SZ", std::gmtime(&now));
  return buf;
}

std::string hostName() {
  char buf[256] = {0};
  if (gethostname(buf, sizeof buf - 1) != 0) return "unknown";
  return buf;
}

std::string quoted(const std::string& s) {
  std::string out = "\"";
  for (char c : s) {
    if (c == '"' || c == '\\') out += '\\';
    out += c;
  }
  return out + "\"";
}

// Progress: a rewritten line on a terminal, a plain log line every 10 s otherwise.
class Progress {
 public:
  explicit Progress(bool enabled) : enabled_(enabled), tty_(isatty(STDERR_FILENO) != 0) {
    start_ = last_ = std::chrono::steady_clock::now();
  }
  void operator()(double t, double t_end) {
    if (!enabled_) return;
    const auto now = std::chrono::steady_clock::now();
    const double since = std::chrono::duration<double>(now - last_).count();
    if (since < (tty_ ? 0.25 : 10.0) && t < t_end) return;
    last_ = now;
    const double wall = std::chrono::duration<double>(now - start_).count();
    const double simulated = t - t_first_;
    const double speed = wall > 0 ? simulated / wall : 0;
    const double eta = speed > 0 ? (t_end - t) / speed : 0;
    char line[160];
    std::snprintf(line, sizeof line, "t = %.3f / %.3f s | %.3g simulated s per wall s | ETA %.0f s", t,
                  t_end, speed, eta);
    if (tty_)
      std::fprintf(stderr, "\r%s   %s", line, t >= t_end ? "\n" : "");
    else
      std::fprintf(stderr, "%s\n", line);
  }
  void setStart(double t) { t_first_ = t; }
  double wallSeconds() const {
    return std::chrono::duration<double>(std::chrono::steady_clock::now() - start_).count();
  }

 private:
  bool enabled_, tty_;
  double t_first_ = 0;
  std::chrono::steady_clock::time_point start_, last_;
};

void printStats(const dynamics::SolverStats& s, double simulated, double wall) {
  std::printf("solver: %ld steps, %ld RHS evaluations, %ld error-test failures, %ld nonlinear "
              "iterations (%ld convergence failures), %ld linear iterations, %ld Jacobians, %ld restarts\n",
              s.steps, s.rhs_evals, s.error_test_fails, s.nonlin_iters, s.nonlin_conv_fails,
              s.lin_iters, s.jac_evals, s.reinits);
  if (simulated > 0 && wall > 0)
    std::printf("speed: %.4g simulated s per wall s (%.3f s wall for %.3f s simulated), %.1f steps "
                "and %.1f RHS evaluations per simulated s\n",
                simulated / wall, wall, simulated, s.steps / simulated, s.rhs_evals / simulated);
}

void appendStatus(const fs::path& dir, const std::string& status, const std::string& message, double t) {
  std::ofstream out(dir / "status.toml", std::ios::app);
  out << "[[event]]\nwhen = " << quoted(isoTime()) << "\nstatus = " << quoted(status)
      << "\nt = " << t << "\nmessage = " << quoted(message) << "\n";
}

int simulate(dynamics::Simulation& sim, Hdf5Sink& sink, const fs::path& dir, const RunOptions& opt) {
  Progress progress(opt.progress);
  progress.setStart(sim.t());
  const double t0 = sim.t();
  try {
    sim.run(sink, (dir / "checkpoints").string(),
            [&](double t, double t_end) { progress(t, t_end); });
  } catch (const std::exception& e) {
    // Keep what was computed: flush the buffered rows (past the last checkpoint, which stays
    // the restart point) and record the failure.
    const bool solver = dynamic_cast<const dynamics::SolverError*>(&e) != nullptr;
    try {
      sink.flush(sim.t(), sim.stats());
    } catch (const std::exception&) {
    }
    appendStatus(dir, solver ? "solver failure" : "error", e.what(), sim.t());
    std::fprintf(stderr, "fetalsim: %s at t = %.9g s: %s\n(results up to this point are in %s; "
                 "the last checkpoint in %s is valid)\n",
                 solver ? "solver failure" : "error", sim.t(), e.what(), sink.path().c_str(),
                 (dir / "checkpoints").c_str());
    return 1;
  }
  appendStatus(dir, "complete", "", sim.t());
  printStats(sim.stats(), sim.t() - t0, progress.wallSeconds());
  std::printf("results: %s\n", sink.path().c_str());
  return 0;
}

}  // namespace

std::string versionReport() {
  std::ostringstream os;
  os << "fetalsim = " << quoted(FETALSIM_VERSION) << "\n"
     << "git_revision = " << quoted(fetalsim::gitRevision()) << "\n"
     << "[dependencies]\n"
     << "simbody = " << quoted(FETALSIM_SIMBODY_VERSION) << "\n"
     << "sundials = " << quoted(SUNDIALS_VERSION) << "\n"
     << "eigen = \"" << EIGEN_WORLD_VERSION << "." << EIGEN_MAJOR_VERSION << "." << EIGEN_MINOR_VERSION << "\"\n"
     << "fcl = " << quoted(FETALSIM_FCL_VERSION) << "\n"
     << "hdf5 = \"" << H5_VERS_MAJOR << "." << H5_VERS_MINOR << "." << H5_VERS_RELEASE << "\"\n"
     << "tomlplusplus = \"" << TOML_LIB_MAJOR << "." << TOML_LIB_MINOR << "." << TOML_LIB_PATCH << "\"\n"
     << "compiler = " << quoted(std::string("g++ ") + __VERSION__) << "\n";
  return os.str();
}

int runInto(const Scenario& scenario, const std::string& dir_name, const RunOptions& opt) {
  const fs::path dir(dir_name);
  Scenario sc = scenario;  // its output keys are filled in from the model below
  if (fs::exists(dir / "results.h5") || fs::exists(dir / "checkpoints"))
    throw InputError(dir_name + ": holds a run already (use `fetalsim resume " + dir_name +
                     "` to continue it, or another --out)");
  CompiledModel cm = compile(sc);
  resolveOutputKeys(sc, cm);
  std::error_code ec;
  fs::create_directories(dir, ec);
  if (ec) throw InputError(dir_name + ": cannot create the output folder: " + ec.message());
  writeText(dir / "scenario.toml", sc.toToml());
  std::ostringstream prov;
  prov << "# fetalsim provenance: what produced this run\n"
       << "seed = " << cm.seed << "\n"
       << "command_line = " << quoted(opt.command_line) << "\n"
       << "start_time = " << quoted(isoTime()) << "\n"
       << "host = " << quoted(hostName()) << "\n"
       << "model = " << quoted(cm.description) << "\n"
       << versionReport();
  writeText(dir / "provenance.toml", prov.str());
  cm.settings.abort_after_checkpoint = opt.abort_after_checkpoint;
  Hdf5Sink sink((dir / "results.h5").string(), cm.engine->outputGroups(), cm.settings.sampling, true);
  for (const auto& st : cm.statics) sink.writeStatic(st.name, st.columns, st.data, st.labels);
  dynamics::Simulation sim(*cm.engine, cm.settings, cm.seed);
  sim.start();
  std::printf("run: %s -> %s\nmodel: %s\n", sc.origin().c_str(), dir_name.c_str(), cm.description.c_str());
  return simulate(sim, sink, dir, opt);
}

int resumeIn(const std::string& dir_name, double duration, const RunOptions& opt) {
  const fs::path dir(dir_name);
  if (!fs::exists(dir / "scenario.toml"))
    throw InputError(dir_name + ": no scenario.toml: not a fetalsim run folder");
  Scenario sc = Scenario::fromFile((dir / "scenario.toml").string());
  if (duration > 0) {
    sc.setValue("run.duration", duration, "--duration");
    writeText(dir / "scenario.toml", sc.toToml());
  }
  CompiledModel cm = compile(sc);
  fs::path which;
  auto payload = dynamics::readLatestCheckpoint(dir / "checkpoints", &which);
  if (!payload) throw InputError(dir_name + ": no valid checkpoint in " + (dir / "checkpoints").string());
  cm.settings.abort_after_checkpoint = opt.abort_after_checkpoint;
  Hdf5Sink sink((dir / "results.h5").string(), cm.engine->outputGroups(), cm.settings.sampling, false);
  dynamics::Simulation sim(*cm.engine, cm.settings, cm.seed);
  sim.restore(*payload, sink);
  {
    std::ofstream prov(dir / "provenance.toml", std::ios::app);
    prov << "\n[[resume]]\nwhen = " << quoted(isoTime()) << "\nfrom_checkpoint = " << quoted(which.string())
         << "\nt = " << sim.t() << "\ncommand_line = " << quoted(opt.command_line) << "\nhost = "
         << quoted(hostName()) << "\ngit_revision = " << quoted(fetalsim::gitRevision()) << "\n";
  }
  std::printf("resume: %s from t = %.9g s (%s)\n", dir_name.c_str(), sim.t(), which.filename().c_str());
  if (sim.t() >= cm.settings.duration) {
    std::printf("the run is complete (t = %g s); pass --duration to extend it\n", sim.t());
    return 0;
  }
  return simulate(sim, sink, dir, opt);
}

}  // namespace fetalsim::scenarios
