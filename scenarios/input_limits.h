#pragma once
// Limits on user input, checked before a parser sees it, and the one helper that quotes user
// text in messages. Scenario files, --set values, model files and MJCF files are all read
// through these, so that every oversized or over-deep input is an InputError (exit 2) naming
// the file and line, never a crash in a parser (toml++ recurses once per level of a dotted key;
// 50,000 levels overflow the stack).

#include <cstddef>
#include <string>
#include <string_view>

namespace fetalsim::scenarios {

/// Largest scenario file: scenarios are a few kilobytes.
constexpr std::size_t kMaxScenarioBytes = std::size_t(1) << 20;  // 1 MiB
/// Largest model file (TOML or MJCF): inline tactile points and springs of a detailed body
/// stay far below it; meshes are separate files.
constexpr std::size_t kMaxModelBytes = std::size_t(64) << 20;  // 64 MiB
/// Largest `--set` assignment.
constexpr std::size_t kMaxSetBytes = std::size_t(64) << 10;  // 64 KiB
/// Deepest TOML nesting: a dotted key a.b.c counts 3, a table header [a.b] 2, each array or
/// inline table one more. fetalsim's deepest is 4.
constexpr int kMaxTomlNesting = 64;
/// Longest user text quoted in a message.
constexpr std::size_t kMaxEchoBytes = 200;

/// User text for a message: control characters escaped (\n, \t, \xNN), so that the message
/// stays one line, and cut to kMaxEchoBytes bytes (at a UTF-8 character boundary) with "…" and
/// the full length.
std::string excerpt(std::string_view text);

/// The whole file `path`, refused with an InputError if it is a directory ("is a directory, not
/// a <what>"), cannot be opened ("cannot open the <what>") or holds more than max_bytes.
std::string readInputFile(const std::string& path, std::size_t max_bytes, const std::string& what);

/// Refuse TOML text nested deeper than kMaxTomlNesting, with an InputError naming origin and
/// line. A conservative pre-scan of the text (strings and comments skipped), made before
/// toml++ parses it.
void checkTomlNesting(std::string_view text, const std::string& origin);

}  // namespace fetalsim::scenarios
