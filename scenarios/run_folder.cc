#include "scenarios/run_folder.h"

#include <fcntl.h>
#include <sys/file.h>
#include <unistd.h>

#include <chrono>
#include <cstdio>
#include <cstring>
#include <ctime>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <map>
#include <sstream>

#include <Eigen/Core>
#include <hdf5.h>
#include <sundials/sundials_config.h>
#include <toml++/toml.h>

#include "dynamics/checkpoint.h"
#include "scenarios/hdf5_sink.h"
#include "scenarios/results_journal.h"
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

// Atomically replace `p` with `text`, synced (a power cut leaves the old or the new file).
void writeText(const fs::path& p, const std::string& text) {
  const fs::path tmp = p.string() + ".tmp";
  {
    std::ofstream out(tmp);
    out << text;
    out.flush();
    if (!out) {
      std::error_code ec;
      fs::remove(tmp, ec);
      throw std::runtime_error("cannot write " + tmp.string());
    }
  }
  dynamics::syncPath(tmp.string());
  fs::rename(tmp, p);
  dynamics::syncPath(p.parent_path().empty() ? "." : p.parent_path().string());
}

// One writer per run folder: an exclusive flock on <dir>/lock, held while the process lives.
class FolderLock {
 public:
  explicit FolderLock(const fs::path& dir) {
    const fs::path f = dir / "lock";
    fd_ = ::open(f.c_str(), O_RDWR | O_CREAT | O_CLOEXEC, 0644);
    if (fd_ < 0) throw InputError(dir.string() + ": cannot create " + f.string() + ": " + std::strerror(errno));
    if (::flock(fd_, LOCK_EX | LOCK_NB) != 0) {
      char buf[32] = {0};
      const ssize_t n = ::pread(fd_, buf, sizeof buf - 1, 0);
      std::string pid = n > 0 ? std::string(buf, static_cast<std::size_t>(n)) : "?";
      while (!pid.empty() && (pid.back() == '\n' || pid.back() == ' ')) pid.pop_back();
      ::close(fd_);
      fd_ = -1;
      throw InputError(dir.string() + ": another fetalsim process (pid " + pid +
                       ") is writing to this run folder; wait for it to end, or use another folder");
    }
    const std::string pid = std::to_string(::getpid()) + "\n";
    if (::ftruncate(fd_, 0) == 0 && ::pwrite(fd_, pid.data(), pid.size(), 0) < 0) {
      // the pid is only for the message of a second writer
    }
  }
  ~FolderLock() {
    if (fd_ >= 0) ::close(fd_);  // releases the lock
  }
  FolderLock(const FolderLock&) = delete;
  FolderLock& operator=(const FolderLock&) = delete;

 private:
  int fd_ = -1;
};

// What a run was built from, stored at the head of each checkpoint: the resolved scenario
// (every key but run.duration, which `resume --duration` may change) and each input file's
// size and FNV-1a hash. `resume` rebuilds it and refuses a run whose inputs changed.
std::map<std::string, std::string> tagEntries(const std::string& tag);

std::string runTag(const Scenario& sc, const CompiledModel& cm) {
  Scenario copy = sc;
  copy.setValue("run.duration", 1.0, "checkpoint tag");
  std::ostringstream os;
  std::string table;
  for (const auto& [key, value] : tagEntries(copy.toToml())) {  // keys and values only
    const std::string t = key.substr(0, key.rfind('.'));
    if (t != table) os << "[" << (table = t) << "]\n";
    os << key.substr(key.rfind('.') + 1) << " = " << value << "\n";
  }
  os << "[fetalsim_input_files]\n";
  for (const auto& f : cm.input_files) {
    std::ifstream in(f, std::ios::binary);
    std::ostringstream bytes;
    bytes << in.rdbuf();
    char hash[32];
    std::snprintf(hash, sizeof hash, "%016llx", static_cast<unsigned long long>(dynamics::fnv1a64(bytes.str())));
    os << quoted(f) << " = \"" << bytes.str().size() << " bytes, fnv1a64 " << hash << "\"\n";
  }
  return os.str();
}

// "table.key" -> value of the lines of a tag (TOML as toToml writes it).
std::map<std::string, std::string> tagEntries(const std::string& tag) {
  std::map<std::string, std::string> out;
  std::istringstream is(tag);
  std::string line, table;
  while (std::getline(is, line)) {
    if (line.empty() || line[0] == '#') continue;
    if (line[0] == '[') {
      table = line.substr(1, line.find(']') - 1);
      continue;
    }
    const auto eq = line.find(" = ");
    if (eq == std::string::npos) continue;
    std::string value = line.substr(eq + 3);
    const auto hash = value.find("  #");
    if (hash != std::string::npos) value.erase(hash);
    out[table + "." + line.substr(0, eq)] = value;
  }
  return out;
}

// The keys and files that differ between two tags, for the message of a refused resume.
std::string tagDifference(const std::string& was, const std::string& now) {
  const auto a = tagEntries(was), b = tagEntries(now);
  std::string diff;
  int n = 0;
  static const std::string files = "fetalsim_input_files.";
  auto add = [&](const std::string& k, const std::string& from, const std::string& to) {
    if (++n > 8) return;
    if (k.compare(0, files.size(), files) == 0) {  // an input file: its name, and its sizes
      auto size = [](const std::string& v) { return v.size() > 1 ? v.substr(1, v.find(',') - 1) : v; };
      diff += (diff.empty() ? "" : "; ") + std::string("the file ") + k.substr(files.size()) + " changed (" +
              size(from) + " -> " + size(to) + ")";
      return;
    }
    diff += (diff.empty() ? "" : "; ") + k + ": " + from + " -> " + to;
  };
  for (const auto& [k, v] : a) {
    auto it = b.find(k);
    if (it == b.end())
      add(k, v, "(absent)");
    else if (it->second != v)
      add(k, v, it->second);
  }
  for (const auto& [k, v] : b)
    if (!a.count(k)) add(k, "(absent)", v);
  if (n > 8) diff += "; and " + std::to_string(n - 8) + " more";
  return diff.empty() ? "the scenario's text differs" : diff;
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
  // During the run: every 0.25 s on a terminal, every 10 s otherwise. The end's line is
  // finish()'s, after the last flush and checkpoint, with the summary's wall time.
  void operator()(double t, double t_end) {
    if (!enabled_ || t >= t_end) return;
    const auto now = std::chrono::steady_clock::now();
    const double since = std::chrono::duration<double>(now - last_).count();
    if (since < (tty_ ? 0.25 : 10.0)) return;
    last_ = now;
    print(t, t_end, std::chrono::duration<double>(now - start_).count(), false);
  }
  /// The last line: the same speed as the summary printStats() gives for wall seconds `wall`.
  void finish(double t, double t_end, double wall) {
    if (enabled_) print(t, t_end, wall, true);
  }
  void setStart(double t) { t_first_ = t; }

 private:
  void print(double t, double t_end, double wall, bool last) const {
    const double simulated = t - t_first_;
    const double speed = wall > 0 ? simulated / wall : 0;
    const double eta = speed > 0 ? (t_end - t) / speed : 0;
    char line[160];
    std::snprintf(line, sizeof line, "t = %.3f / %.3f s | %.4g simulated s per wall s | ETA %.0f s", t, t_end, speed,
                  eta);
    if (tty_)
      std::fprintf(stderr, "\r%s   %s", line, last ? "\n" : "");
    else
      std::fprintf(stderr, "%s\n", line);
  }

 public:
  double wallSeconds() const {
    return std::chrono::duration<double>(std::chrono::steady_clock::now() - start_).count();
  }

 private:
  bool enabled_, tty_;
  double t_first_ = 0;
  std::chrono::steady_clock::time_point start_, last_;
};

// The counters since t = 0 (a resumed run's include the checkpoint's), and, for a resumed run,
// those of this process's span [t0, t1] alone, from which the speed is taken.
void printStats(const dynamics::SolverStats& total, const dynamics::SolverStats& at_t0, double t0, double t1,
                double wall) {
  auto counters = [](const char* what, const dynamics::SolverStats& s) {
    std::printf("%s%ld steps, %ld RHS evaluations, %ld error-test failures, %ld nonlinear "
                "iterations (%ld convergence failures), %ld linear iterations, %ld Jacobians, %ld restarts\n",
                what, s.steps, s.rhs_evals, s.error_test_fails, s.nonlin_iters, s.nonlin_conv_fails, s.lin_iters,
                s.jac_evals, s.reinits);
  };
  dynamics::SolverStats span = total;
  span -= at_t0;
  if (t0 > 0) {
    counters("solver (since t = 0): ", total);
    char what[96];
    std::snprintf(what, sizeof what, "solver (this resume, t = %.6g to %.6g s): ", t0, t1);
    counters(what, span);
  } else {
    counters("solver: ", total);
  }
  const double simulated = t1 - t0;
  if (simulated > 0 && wall > 0)
    std::printf("speed: %.4g simulated s per wall s (%.3f s wall for %.3f s simulated), %.1f steps "
                "and %.1f RHS evaluations per simulated s\n",
                simulated / wall, wall, simulated, span.steps / simulated, span.rhs_evals / simulated);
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
  const dynamics::SolverStats at_t0 = sim.stats();
  try {
    sim.run(sink, (dir / "checkpoints").string(),
            [&](double t, double t_end) { progress(t, t_end); });
  } catch (const std::exception& e) {
    // Keep what was computed: flush the buffered rows (past the last checkpoint, which stays
    // the restart point) and record the failure.
    // After a failed write (a full disk) nothing more is written: the file holds what its
    // last complete flush wrote.
    const bool solver = dynamic_cast<const dynamics::SolverError*>(&e) != nullptr;
    std::string kept = "results up to the last complete flush are in " + sink.path();
    if (!sink.failed()) {
      try {
        sink.flush(sim.t(), sim.stats());
        kept = "results up to this point are in " + sink.path();
      } catch (const std::exception&) {
      }
    }
    appendStatus(dir, solver ? "solver failure" : "error", e.what(), sim.t());
    fs::path which;
    std::string restart = "no checkpoint was written: `fetalsim resume " + dir.string() + "` starts the run again";
    if (auto payload = dynamics::readLatestCheckpoint(dir / "checkpoints", &which)) {
      char buf[64];
      std::snprintf(buf, sizeof buf, "%.9g", dynamics::Simulation::peek(*payload).t);
      restart = "the newest checkpoint, " + which.filename().string() + " (t = " + buf + " s), is valid: `fetalsim resume " +
                dir.string() + "` continues from it";
    }
    std::fprintf(stderr, "fetalsim: %s at t = %.9g s: %s\n(%s; %s)\n", solver ? "solver failure" : "error", sim.t(),
                 e.what(), kept.c_str(), restart.c_str());
    return 1;
  }
  appendStatus(dir, "complete", "", sim.t());
  const double wall = progress.wallSeconds();
  progress.finish(sim.t(), sim.t(), wall);
  printStats(sim.stats(), at_t0, t0, sim.t(), wall);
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

namespace {

// Start `sc` (compiled as `cm`) from t = 0 in `dir`, whose scenario.toml and provenance.toml
// are written: a new results.h5, then the run.
int startRun(const Scenario& sc, CompiledModel& cm, const fs::path& dir, const RunOptions& opt) {
  cm.settings.abort_after_checkpoint = opt.abort_after_checkpoint;
  Hdf5Sink sink((dir / "results.h5").string(), cm.engine->outputGroups(), cm.settings.sampling, true);
  for (const auto& st : cm.statics) sink.writeStatic(st.name, st.columns, st.data, st.labels);
  dynamics::Simulation sim(*cm.engine, cm.settings, cm.seed);
  sim.setCheckpointTag(runTag(sc, cm));
  sim.start();
  std::printf("run: %s -> %s\nmodel: %s\n", sc.origin().c_str(), dir.string().c_str(), cm.description.c_str());
  return simulate(sim, sink, dir, opt);
}

bool holdsRun(const fs::path& dir) {
  return fs::exists(dir / "results.h5") || fs::exists(dir / "checkpoints") || fs::exists(dir / "scenario.toml");
}

}  // namespace

int runInto(const Scenario& scenario, const std::string& dir_name, const RunOptions& opt) {
  const fs::path dir(dir_name);
  Scenario sc = scenario;  // its output keys are filled in from the model below
  const std::string taken = dir_name + ": holds a run already (`fetalsim resume " + dir_name +
                            "` continues it, from t = 0 if it has no checkpoint yet; or choose another --out)";
  if (holdsRun(dir)) throw InputError(taken);
  CompiledModel cm = compile(sc);
  resolveOutputKeys(sc, cm);
  std::error_code ec;
  fs::create_directories(dir, ec);
  if (ec) throw InputError(dir_name + ": cannot create the output folder: " + ec.message());
  FolderLock lock(dir);
  if (holdsRun(dir)) throw InputError(taken);  // another process started one meanwhile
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
  return startRun(sc, cm, dir, opt);
}

int resumeIn(const std::string& dir_name, double duration, const RunOptions& opt) {
  const fs::path dir(dir_name);
  if (!fs::exists(dir / "scenario.toml"))
    throw InputError(dir_name + ": no scenario.toml: not a fetalsim run folder");
  FolderLock lock(dir);
  Scenario sc = Scenario::fromFile((dir / "scenario.toml").string());
  const bool new_duration = duration > 0;
  fs::path which;
  std::vector<std::string> problems;
  auto payload = dynamics::readLatestCheckpoint(dir / "checkpoints", &which, &problems);
  if (!payload && !problems.empty())
    throw InputError(dir_name + ": no valid checkpoint in " + (dir / "checkpoints").string() + " (" + problems.front() +
                     (problems.size() > 1 ? "; and " + std::to_string(problems.size() - 1) + " more" : "") + ")");
  const auto head = payload ? dynamics::Simulation::peek(*payload) : dynamics::Simulation::CheckpointHead{};
  if (payload) {
    if (new_duration && duration < head.t) {
      char buf[160];
      std::snprintf(buf, sizeof buf, "--duration %.9g is below the time the run has reached (t = %.9g s at %s)",
                    duration, head.t, which.filename().c_str());
      throw InputError(dir_name + ": " + buf + "; a run is never cut back");
    }
  }
  if (new_duration) sc.setValue("run.duration", duration, "--duration");
  CompiledModel cm = compile(sc);
  if (!payload) {
    // Killed before its first checkpoint: nothing to continue, so start again from t = 0
    // with the recorded scenario (results.h5 and its journal are made anew).
    if (new_duration) writeText(dir / "scenario.toml", sc.toToml());
    std::error_code ec;
    fs::remove(dir / "results.h5", ec);
    fs::remove(dir / "results.h5.journal", ec);
    {
      std::ofstream prov(dir / "provenance.toml", std::ios::app);
      prov << "\n[[restart]]\nwhen = " << quoted(isoTime()) << "\nreason = \"no checkpoint had been written\""
           << "\ncommand_line = " << quoted(opt.command_line) << "\nhost = " << quoted(hostName())
           << "\ngit_revision = " << quoted(fetalsim::gitRevision()) << "\n";
    }
    std::printf("resume: %s has no checkpoint yet: starting it again from t = 0\n", dir_name.c_str());
    return startRun(sc, cm, dir, opt);
  }
  const std::string tag = runTag(sc, cm), &was = head.tag;
  if (tag != was)
    throw InputError(dir_name + ": the run's inputs changed since " + which.filename().string() +
                     " was written (" + tagDifference(was, tag) +
                     "): restore them, or start a new run with `fetalsim run`");
  if (new_duration) writeText(dir / "scenario.toml", sc.toToml());
  cm.settings.abort_after_checkpoint = opt.abort_after_checkpoint;
  Hdf5Sink sink((dir / "results.h5").string(), cm.engine->outputGroups(), cm.settings.sampling, false);
  dynamics::Simulation sim(*cm.engine, cm.settings, cm.seed);
  sim.setCheckpointTag(tag);
  sim.restore(*payload, sink);
  if (sim.t() >= cm.settings.duration) {  // nothing to do: no [[resume]] entry either
    std::printf("resume: %s: the run is complete (t = %g s); pass --duration to extend it\n", dir_name.c_str(),
                sim.t());
    return 0;
  }
  {
    std::ofstream prov(dir / "provenance.toml", std::ios::app);
    prov << "\n[[resume]]\nwhen = " << quoted(isoTime()) << "\nfrom_checkpoint = " << quoted(which.string())
         << "\nt = " << sim.t() << "\ncommand_line = " << quoted(opt.command_line) << "\nhost = "
         << quoted(hostName()) << "\ngit_revision = " << quoted(fetalsim::gitRevision()) << "\n";
  }
  std::printf("resume: %s from t = %.9g s (%s)\n", dir_name.c_str(), sim.t(), which.filename().c_str());
  return simulate(sim, sink, dir, opt);
}

int recoverIn(const std::string& dir_name) {
  const fs::path dir(dir_name);
  if (!fs::exists(dir / "scenario.toml"))
    throw InputError(dir_name + ": no scenario.toml: not a fetalsim run folder");
  FolderLock lock(dir);
  FileJournal journal((dir / "results.h5").string());
  const bool undone = journal.recover();
  std::printf("recover: %s: %s\n", dir_name.c_str(),
              undone ? "an interrupted write of results.h5 was undone: the file is as its last complete flush left it"
                     : "results.h5 needed no recovery");
  fs::path which;
  if (auto payload = dynamics::readLatestCheckpoint(dir / "checkpoints", &which))
    std::printf("newest checkpoint: %s (t = %.9g s); `fetalsim resume %s` continues the run\n",
                which.filename().c_str(), dynamics::Simulation::peek(*payload).t, dir_name.c_str());
  else
    std::printf("no checkpoint: `fetalsim resume %s` starts the run again from t = 0\n", dir_name.c_str());
  return 0;
}

}  // namespace fetalsim::scenarios
