#pragma once
// One run = one output folder: scenario.toml (resolved), provenance.toml, results.h5,
// checkpoints/. These helpers write the text files and run or resume a simulation into it.

#include <functional>
#include <string>

#include "scenarios/models.h"
#include "scenarios/scenario.h"

namespace fetalsim::scenarios {

struct RunOptions {
  std::string command_line;
  bool progress = true;  ///< progress line on a terminal, log lines otherwise
  long abort_after_checkpoint = 0;  ///< testing aid (see RunSettings)
};

/// Fresh run of `sc` into `dir` (created; must not hold a previous run). Returns the exit
/// status: 0 done, 1 solver or runtime failure (what was written stays readable).
int runInto(const Scenario& sc, const std::string& dir, const RunOptions& opt);

/// Continue the run in `dir` from its newest checkpoint, to `duration` (<= 0: the recorded
/// duration).
int resumeIn(const std::string& dir, double duration, const RunOptions& opt);

/// Undo an interrupted write of `dir`'s results.h5 (a kill inside a flush), without running.
int recoverIn(const std::string& dir);

/// fetalsim's version, its git revision and its dependencies' versions, as TOML lines.
std::string versionReport();

}  // namespace fetalsim::scenarios
