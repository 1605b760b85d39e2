#pragma once
// The resume tests' common run: a model run whole, and the same model run to an earlier end
// (with a checkpoint there) whose checkpoint payload restores into a new simulation of the
// whole model that runs on to its end. The tests compare the two ends.
#include <memory>

#include "dynamics/memory_sink.h"
#include "dynamics/simulation.h"
#include "scenarios/models.h"

namespace fetalsim::testing {

struct ResumedRun {
  std::unique_ptr<dynamics::MemorySink> sink_full, sink_part;
  std::unique_ptr<dynamics::Simulation> full, resumed;
  double t_restored = 0;  ///< the time the resumed simulation started from
};

/// `whole` run to its end; `part` (the same model to an earlier end) run, its checkpoint
/// restored into a simulation of `whole` that runs on, writing after part's samples. Both
/// compiled models must outlive the result.
inline ResumedRun runAndResume(const scenarios::CompiledModel& whole, const scenarios::CompiledModel& part) {
  ResumedRun r;
  r.sink_full = std::make_unique<dynamics::MemorySink>(whole.engine->outputGroups());
  r.full = std::make_unique<dynamics::Simulation>(*whole.engine, whole.settings, whole.seed);
  r.full->start();
  r.full->run(*r.sink_full, "");
  r.sink_part = std::make_unique<dynamics::MemorySink>(part.engine->outputGroups());
  dynamics::Simulation first(*part.engine, part.settings, part.seed);
  first.start();
  first.run(*r.sink_part, "");
  const std::string payload = first.checkpoint(*r.sink_part);
  r.resumed = std::make_unique<dynamics::Simulation>(*whole.engine, whole.settings, whole.seed);
  r.resumed->restore(payload, *r.sink_part);
  r.t_restored = r.resumed->t();
  r.resumed->run(*r.sink_part, "");
  return r;
}

}  // namespace fetalsim::testing
