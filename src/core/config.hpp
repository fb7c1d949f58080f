// Case files: TOML input validated against a schema of every key millsim accepts.
//
// The schema is the single registry of input keys: `millsim describe` prints it, the
// validator checks type, range and choices against it, and defaults come from it. A bad
// value becomes a ConfigError whose message names the source (file or --set), the key, the
// value and what was expected, so the command line can print it as one line.
#pragma once

#include <toml++/toml.h>

#include <array>
#include <map>
#include <optional>
#include <stdexcept>
#include <string>
#include <vector>

namespace millsim {

class ConfigError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

// Vector3: an array of three numbers. TableArray: an array of tables ([[mill.liner]]) whose
// members are the keys below its path; in a file they appear as "mill.liner[0].file".
enum class KeyType { Integer, Real, String, Boolean, Vector3, TableArray };

struct KeySpec {
  std::string path;  // dotted, e.g. "particles.fill.radius"
  KeyType type = KeyType::Real;
  std::string unit;          // SI unit, "" when dimensionless
  std::string meaning;       // one line for `millsim describe`
  std::string default_text;  // "" = no default
  double min = -1e300, max = 1e300;
  bool min_inclusive = true, max_inclusive = true;
  std::vector<std::string> choices;  // for strings
  std::string table_array;           // the array of tables this key belongs to ("" = none)
  bool file_path = false;            // a string naming a file relative to the case file
};

// A bound on a real or integer key, used to build the schema readably.
struct Range {
  double min = -1e300, max = 1e300;
  bool min_inclusive = true, max_inclusive = true;
};
Range positive();
Range non_negative();
Range between(double lo, double hi, bool lo_inclusive = true, bool hi_inclusive = true);

class Schema {
 public:
  void add_real(const std::string& path, const std::string& unit, const std::string& meaning,
                std::optional<double> default_value, Range range = {});
  void add_integer(const std::string& path, const std::string& meaning,
                   std::optional<long long> default_value, Range range = {});
  void add_string(const std::string& path, const std::string& meaning,
                  std::optional<std::string> default_value, std::vector<std::string> choices = {});
  void add_boolean(const std::string& path, const std::string& meaning,
                   std::optional<bool> default_value);
  void add_vector(const std::string& path, const std::string& unit, const std::string& meaning,
                  std::optional<std::array<double, 3>> default_value);
  // A file name, relative to the case file's folder unless absolute; written absolute in the
  // resolved case (so that `resume` finds it from the output folder).
  void add_file(const std::string& path, const std::string& meaning);
  // An array of tables; the keys added after it under "path." are its members.
  void add_table_array(const std::string& path, const std::string& meaning);

  // The key of `path`, with any table index left out ("mill.liner[2].file" ->
  // "mill.liner.file"); nullptr for an unknown key.
  const KeySpec* find(const std::string& path) const;
  const std::vector<KeySpec>& keys() const { return keys_; }
  std::string describe() const;  // the table printed by `millsim describe`

 private:
  void push(KeySpec k);  // marks members of an earlier array of tables
  std::vector<KeySpec> keys_;
};

// A parsed, validated case: the TOML document plus where every key came from.
class CaseFile {
 public:
  // Parses `text` (named `source` in messages) and applies overrides "key.path=value".
  // Throws ConfigError on the first problem found.
  static CaseFile parse(const Schema& schema, const std::string& text, const std::string& source,
                        const std::vector<std::string>& overrides = {});
  static CaseFile load(const Schema& schema, const std::string& path,
                       const std::vector<std::string>& overrides = {});

  bool has(const std::string& path) const;  // given explicitly (file or --set)
  double real(const std::string& path) const;
  long long integer(const std::string& path) const;
  std::string string(const std::string& path) const;
  bool boolean(const std::string& path) const;
  std::array<double, 3> vector3(const std::string& path) const;
  // A file key's value resolved against the case file's folder (absolute, normalised).
  std::string file_path(const std::string& path) const;
  // Number of tables in an array of tables (0 when absent).
  int table_count(const std::string& path) const;

  // "SOURCE: key = value: expected WHAT" - for cross-key checks done by the caller.
  [[noreturn]] void fail(const std::string& path, const std::string& expected) const;
  std::string value_text(const std::string& path) const;
  std::string origin(const std::string& path) const;

  // The complete case with every default filled in, as TOML (written next to results).
  std::string resolved_toml() const;
  const std::string& source() const { return source_; }

 private:
  const KeySpec& spec(const std::string& path) const;
  const toml::node* node(const std::string& path) const;
  void validate();

  const Schema* schema_ = nullptr;
  toml::table table_;
  std::string source_;
  std::map<std::string, std::string> origins_;  // key -> "file" or "--set key=value"
};

}  // namespace millsim
