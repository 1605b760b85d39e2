// Fuzz target: the MJCF reader (readMjcfString: MuJoCo XML to a ModelDescription). Mesh files
// are looked up next to FETALSIM_FUZZ_MESH_DIR's model. A rejection must be an InputError; any
// other exception escapes and libFuzzer reports it.
#include <cstddef>
#include <cstdint>
#include <string>

#include "scenarios/mjcf_reader.h"
#include "scenarios/scenario.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string text(reinterpret_cast<const char*>(data), size);
  try {
    (void)fetalsim::scenarios::readMjcfString(text, std::string(FETALSIM_FUZZ_MESH_DIR) + "/fuzz.xml");
  } catch (const fetalsim::scenarios::InputError&) {
  }
  return 0;
}
