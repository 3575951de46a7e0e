// Strict reading of the YAML files pointact loads at start-up (calibration, pointactd config).
// Every error names the file, the line, the dotted field path, what was expected and what was found,
// and keys nobody asked for are errors, so a typo in a field name never silently becomes a default.
#pragma once

#include <yaml-cpp/yaml.h>

#include <cstddef>
#include <cstdint>
#include <set>
#include <stdexcept>
#include <string>
#include <vector>

namespace pointact::config {

/// Thrown by MapReader; what() is the complete user-facing message.
struct YamlError : std::runtime_error {
  using std::runtime_error::runtime_error;
};

/// Reads one YAML mapping and remembers which keys were consumed.
class MapReader {
 public:
  /// `path` is the dotted field path of `node` ("" for the document root); `file` names the source.
  MapReader(const YAML::Node& node, std::string path, std::string file);

  bool has(const std::string& key) const;

  double number(const std::string& key);    ///< any finite number
  double positive(const std::string& key);  ///< finite and > 0
  double non_negative(const std::string& key);
  int integer(const std::string& key, int min_value, int max_value);
  /// A finite number within [min_value, max_value]: rates and limits that a huge or tiny value would
  /// overflow or make meaningless (1e300 ms, 1e-300 Hz) are refused here, not clamped.
  double in_range(const std::string& key, double min_value, double max_value);
  /// A duration written in milliseconds within [min_ms, max_ms], returned in nanoseconds.
  std::int64_t duration_ms(const std::string& key, double min_ms, double max_ms);
  bool boolean(const std::string& key);
  std::string string(const std::string& key);
  /// One of `allowed`; the error lists them.
  std::string choice(const std::string& key, const std::vector<std::string>& allowed);
  /// A flat sequence of exactly `count` finite numbers.
  std::vector<double> numbers(const std::string& key, std::size_t count);
  /// A sequence of `rows` sequences of `cols` finite numbers, row-major.
  std::vector<double> matrix(const std::string& key, std::size_t rows, std::size_t cols);
  MapReader map(const std::string& key);

  /// Throws naming every key of this mapping that no accessor consumed.
  void finish() const;

  /// "file:line: field 'a.b': <what>"; for errors found after reading (e.g. cross-field checks).
  [[noreturn]] void fail(const std::string& key, const std::string& what) const;

  const std::string& file() const { return file_; }
  std::string field_path(const std::string& key) const;

 private:
  YAML::Node require(const std::string& key);
  std::string where(const YAML::Node& at) const;
  double finite_scalar(const YAML::Node& value, const std::string& field_path) const;

  YAML::Node node_;
  std::string path_;
  std::string file_;
  std::set<std::string> consumed_;
};

/// Parses `text` (named `file` in messages); syntax errors become YamlError with the line.
YAML::Node parse_yaml(const std::string& text, const std::string& file);

/// Reads a whole file; a missing or unreadable file becomes YamlError naming it.
std::string read_text_file(const std::string& path);

/// Shortest decimal that reads back to the same double, for lossless YAML output.
std::string format_double(double value);

}  // namespace pointact::config
