// Fuzz target: the model-file reader (readModelText: TOML text to a ModelDescription, every
// check of a model file). Mesh files are looked up in FETALSIM_FUZZ_MESH_DIR. A rejection must
// be an InputError; any other exception escapes and libFuzzer reports it.
#include <cstddef>
#include <cstdint>
#include <string>

#include "scenarios/model_file.h"
#include "scenarios/scenario.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string text(reinterpret_cast<const char*>(data), size);
  try {
    (void)fetalsim::scenarios::readModelText(text, "fuzz.toml", FETALSIM_FUZZ_MESH_DIR);
  } catch (const fetalsim::scenarios::InputError&) {
  }
  return 0;
}
