#pragma once
// Scenarios: a TOML file of dotted keys ("solver.rtol"), each declared once in the key
// schema with its type, documented default, unit and allowed range or values. Parsing
// rejects malformed TOML, unknown keys, wrong types and out-of-range values with an
// InputError that names the file, the key and what is allowed. `--set key=value` overrides
// go through the same checks. The resolved scenario (every key, defaults filled in) is what a
// run records next to its results and what `fetalsim resume` reads back.

#include <cstdint>
#include <filesystem>
#include <map>
#include <stdexcept>
#include <string>
#include <variant>
#include <vector>

namespace fetalsim::scenarios {

/// Bad user input: the message names the file, the key and the allowed range. Exit code 2.
class InputError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

using Value = std::variant<bool, std::int64_t, double, std::string>;

struct KeySpec {
  std::string key;  ///< dotted
  Value default_value;
  double min = 0, max = 0;              ///< numbers: inclusive range
  bool min_open = false;                ///< (min, max] instead of [min, max]
  std::vector<std::string> choices;     ///< strings: allowed values
  std::string unit;
  std::string doc;
};

/// Every key fetalsim knows, in documentation order.
const std::vector<KeySpec>& keySchema();
const KeySpec* findKey(const std::string& key);
/// The pattern key output.<group>.rate or .window that `key` is, or null.
const KeySpec* outputGroupKey(const std::string& key);
/// The scripted torques' pattern keys torque.<name>.<field> (the test actuator), and the one
/// that `key` is, or null.
const std::vector<KeySpec>& torqueKeySchema();
const KeySpec* torqueKey(const std::string& key);

class Scenario {
 public:
  /// All defaults.
  Scenario();
  /// Parse a scenario file (keys it does not set keep their defaults).
  static Scenario fromFile(const std::string& path);
  /// Parse TOML text; `origin` names it in messages.
  static Scenario fromString(const std::string& toml, const std::string& origin);

  /// Apply one "key=value" override (value in TOML syntax; a bare word is a string).
  /// One `--set key=value`: one line, one key, at most kMaxSetBytes (scenarios/input_limits.h).
  void set(const std::string& assignment);
  /// Set `key` from the TOML text of a value (a bare word is a string); `origin` ("--set",
  /// "--seed") names it in messages. An integer literal beyond int64 is out of range.
  void setText(const std::string& key, const std::string& text, const std::string& origin);
  void setValue(const std::string& key, const Value& v, const std::string& origin);

  double number(const std::string& key) const;
  std::int64_t integer(const std::string& key) const;
  bool flag(const std::string& key) const;
  const std::string& text(const std::string& key) const;
  bool isDefault(const std::string& key) const;
  /// Names of the scripted torques (tables torque.<name>) this scenario sets, in key order.
  std::vector<std::string> torqueNames() const;
  /// Whether `key` has a value (every schema key has; a pattern key only once set).
  bool has(const std::string& key) const;
  /// The output.<group>.rate/.window keys this scenario holds, in key order.
  std::vector<std::string> outputGroupKeys() const;

  /// The resolved scenario as TOML: every key, grouped in tables, with its doc as a comment.
  std::string toToml() const;
  /// Where the scenario came from (file path or "<string>").
  const std::string& origin() const { return origin_; }

 private:
  /// Make a relative model.file absolute against `base` (empty: the working directory).
  void resolvePaths(const std::filesystem::path& base);
  std::map<std::string, Value> values_;
  std::map<std::string, bool> explicit_;
  std::string origin_ = "<defaults>";
};

std::string formatValue(const Value& v);

}  // namespace fetalsim::scenarios
