#pragma once
// Validation cases: each runs a scenario through the same path a user's run takes
// (scenario → compiled model → simulation) and compares a measured value with an independent
// reference, within a stated tolerance. `fetalsim validate` prints one line per check.

#include <cstdio>
#include <functional>
#include <string>
#include <vector>

namespace fetalsim::validation {

struct CheckResult {
  std::string name;
  std::string quantity;   ///< what was measured
  double measured = 0;
  double expected = 0;
  double tolerance = 0;   ///< on |measured - expected| (or as `comparison` says)
  std::string comparison; ///< how measured is compared ("abs err <=", "rel err <=", ">=")
  bool pass = false;
  std::string detail;     ///< the reference, and anything else worth knowing
};

struct Case {
  std::string name;
  std::string summary;
  std::function<std::vector<CheckResult>()> run;
};

const std::vector<Case>& cases();
/// The muscle, neural and contact kernel cases (kernel_cases.cc).
std::vector<Case> kernelCases();

/// Run the named cases (all if empty), print a table; true if every check passed. Unknown
/// names throw scenarios::InputError.
bool runCases(const std::vector<std::string>& names, std::FILE* out);

/// Reference values, exposed for the tests.
double pendulumPeriodExact(double length, double gravity, double amplitude_rad);
double delayEquationExact(double t);  ///< y' = -y(t-1), y = 1 for t <= 0

}  // namespace fetalsim::validation
