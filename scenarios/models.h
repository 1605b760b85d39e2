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

struct CompiledModel {
  std::unique_ptr<dynamics::Engine> engine;
  dynamics::RunSettings settings;
  std::uint64_t seed = 1;
  std::string description;  ///< one line, for `fetalsim info`
};

/// Throws InputError for a scenario that cannot be built (naming the key).
CompiledModel compile(const Scenario& sc);

}  // namespace fetalsim::scenarios
