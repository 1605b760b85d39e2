// Fuzz target: the scenario reader. The input is read as a scenario file (Scenario::fromString)
// and, line by line, as --set assignments (Scenario::set). A rejection must be an InputError;
// any other exception escapes and libFuzzer reports it (the CLI would say exit 1, not 2), as it
// reports crashes, leaks and undefined behaviour. What is accepted must read back: the resolved
// scenario (toToml) parses to the same TOML text.
#include <algorithm>
#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <string>

#include "scenarios/scenario.h"

using fetalsim::scenarios::InputError;
using fetalsim::scenarios::Scenario;

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string text(reinterpret_cast<const char*>(data), size);
  try {
    const Scenario sc = Scenario::fromString(text, "fuzz.toml");
    const std::string resolved = sc.toToml();
    const Scenario back = Scenario::fromString(resolved, "fuzz.toml");
    if (back.toToml() != resolved) std::abort();  // the resolved scenario must read back
  } catch (const InputError&) {
  }
  // The same text as one --set, and each of its lines as one.
  Scenario sc;
  try {
    sc.set(text);
  } catch (const InputError&) {
  }
  std::size_t start = 0;
  for (int n = 0; start <= text.size() && n < 64; ++n) {
    const std::size_t end = std::min(text.find('\n', start), text.size());
    try {
      sc.set(text.substr(start, end - start));
    } catch (const InputError&) {
    }
    start = end + 1;
  }
  try {
    const Scenario back = Scenario::fromString(sc.toToml(), "resolved.toml");
    (void)back;
  } catch (const InputError&) {
    std::abort();  // what --set accepted must read back
  }
  return 0;
}
