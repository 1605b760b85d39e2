#pragma once
// Model files: a body, its sites, skin, tactile points, muscles and spinal-circuit wiring as a
// TOML file (the format is documented in README.md, "Model files"), read into a
// ModelDescription. Paths inside a model file (meshes, the file it extends) are relative to
// that file.
//
// `extends = "base.toml"` reads the base first and lays the file over it: tables merge key by
// key; arrays of tables whose entries have a `name` (segment, site, muscle, skin by segment)
// merge entry by entry (an entry with a known name changes that entry's keys, a new name is
// appended); any other value replaces the base's.
//
// Every problem is an InputError with one line naming the file (and line), the table and the
// key: unknown keys, bad references (a muscle on a segment that does not exist, a via point
// on a segment off the muscle's path), duplicate names, out-of-range values, missing or
// malformed mesh files.

#include <string>

#include "scenarios/model_description.h"

namespace fetalsim::scenarios {

/// Read a model file (TOML), or an MJCF file if its name ends in ".xml" (scenarios/mjcf_reader;
/// `keyframe` names the MJCF key that gives the initial state, empty: the first key).
ModelDescription readModelFile(const std::string& path, const std::string& keyframe = "");

/// Read a model description from TOML text; `origin` names it in messages and `base_dir`
/// resolves relative paths.
ModelDescription readModelText(const std::string& toml, const std::string& origin, const std::string& base_dir);

}  // namespace fetalsim::scenarios
