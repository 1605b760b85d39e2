#pragma once
// Scenario → compiled model: the body description and ODE blocks for `model.kind`, laid out
// in one immutable Engine, plus the run settings (solver, checkpoints, sampling). Everything
// the scenario can get wrong is checked here, once, before a run starts.

#include <memory>
#include <string>

#include "dynamics/engine.h"
#include "dynamics/simulation.h"
#include "scenarios/scenario.h"

namespace fetalsim::scenarios {

/// A table describing the model (tactile points, muscles), written once to results.h5 under
/// /model/<name> so that analyses need not know the layouts.
struct StaticTable {
  std::string name;
  std::vector<std::string> columns;
  std::vector<double> data;  ///< row-major
  std::vector<std::string> labels;  ///< names that an index column refers to (tactile_points: the regions)
};

struct CompiledModel {
  std::vector<StaticTable> statics;
  std::unique_ptr<dynamics::Engine> engine;
  dynamics::RunSettings settings;
  std::uint64_t seed = 1;
  std::string description;  ///< one line, for `fetalsim info`
  std::string report;       ///< what the model description built, table by table, for `fetalsim info`
  std::vector<std::string> input_files;  ///< the files read (model file, its bases, meshes), absolute
};

/// Throws InputError for a scenario that cannot be built (naming the key).
CompiledModel compile(const Scenario& sc);

/// Fill in the output.<group>.rate and .window keys that `sc` does not set with the rates the
/// model's groups declare, so that the resolved scenario lists every group's sampling.
void resolveOutputKeys(Scenario& sc, const CompiledModel& cm);

}  // namespace fetalsim::scenarios
