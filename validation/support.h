#pragma once
// Shared pieces of the validation cases: a scenario run kept in memory, and a check against a
// reference with an absolute or relative tolerance.

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <memory>
#include <string>
#include <vector>

#include "dynamics/memory_sink.h"
#include "dynamics/simulation.h"
#include "scenarios/models.h"
#include "scenarios/scenario.h"
#include "validation/cases.h"

namespace fetalsim::validation {

inline std::string fmt(const char* f, double v) {
  char b[64];
  std::snprintf(b, sizeof b, f, v);
  return b;
}

/// The folder of the model files (models/ of the source tree; FETALSIM_MODEL_DIR overrides).
inline std::string modelDir() {
  const char* env = std::getenv("FETALSIM_MODEL_DIR");
  return env && *env ? env : FETALSIM_MODEL_DIR;
}

/// A scenario of `kind` on the model file `model` (under modelDir(); empty for none) with the
/// given overrides, compiled and run to its end into memory.
struct MemoryRun {
  scenarios::Scenario scenario;
  scenarios::CompiledModel model;
  std::unique_ptr<dynamics::Simulation> sim;
  std::unique_ptr<dynamics::MemorySink> sink;

  MemoryRun(const std::string& kind, const std::string& model_file, const std::vector<std::string>& sets)
      : scenario(scenarios::Scenario::fromString(
            "[model]\nkind = \"" + kind + "\"\nfile = \"" + (model_file.empty() ? "" : modelDir() + "/" + model_file) + "\"\n",
            "validation:" + kind)) {
    for (const auto& s : sets) scenario.set(s);
    model = scenarios::compile(scenario);
    sim = std::make_unique<dynamics::Simulation>(*model.engine, model.settings, model.seed);
    sink = std::make_unique<dynamics::MemorySink>(model.engine->outputGroups());
    sim->start();
  }
  void run(const dynamics::ProgressFn& on_step = {}) { sim->run(*sink, "", on_step); }
};

/// |measured − expected| (divided by |expected| if relative) within tol.
inline CheckResult check(const std::string& name, const std::string& quantity, double measured, double expected,
                         double tol, bool relative, const std::string& detail) {
  CheckResult r;
  r.name = name;
  r.quantity = quantity;
  r.measured = measured;
  r.expected = expected;
  r.tolerance = tol;
  r.comparison = relative ? "rel err <=" : "abs err <=";
  const double err = std::abs(measured - expected) / (relative ? std::abs(expected) : 1.0);
  r.pass = err <= tol;
  r.detail = detail + "; error " + fmt("%.2e", err);
  return r;
}

}  // namespace fetalsim::validation
