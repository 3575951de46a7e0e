#include "pointact/config/yaml_reader.h"

#include <cerrno>
#include <charconv>
#include <cmath>
#include <cstring>
#include <fstream>
#include <map>
#include <sstream>
#include <system_error>

#include "pointact/core/file_io.h"

namespace pointact::config {
namespace {

std::string describe(const YAML::Node& value) {
  switch (value.Type()) {
    case YAML::NodeType::Null:
      return "nothing (null)";
    case YAML::NodeType::Scalar:
      return "'" + value.Scalar() + "'";
    case YAML::NodeType::Sequence:
      return "a sequence of " + std::to_string(value.size()) + " items";
    case YAML::NodeType::Map:
      return "a mapping";
    default:
      return "an undefined value";
  }
}

}  // namespace

MapReader::MapReader(const YAML::Node& node, std::string path, std::string file)
    : node_(node), path_(std::move(path)), file_(std::move(file)) {
  if (!node_.IsMap()) {
    std::string what = path_.empty() ? std::string("document") : "field '" + path_ + "'";
    throw YamlError(where(node_) + what + ": expected a mapping, found " + describe(node_));
  }
  // YAML allows any node as a key (`? [a, b] : 1`); yaml-cpp would throw its own exception when one is
  // read as a name, which no caller expects.
  for (const auto& kv : node_) {
    if (!kv.first.IsScalar()) {
      throw YamlError(where(kv.first) + (path_.empty() ? std::string("document") : "field '" + path_ + "'") +
                      ": a key must be a plain name, found " + describe(kv.first));
    }
  }
}

std::string MapReader::field_path(const std::string& key) const { return path_.empty() ? key : path_ + "." + key; }

std::string MapReader::where(const YAML::Node& at) const {
  const YAML::Mark mark = at.Mark();
  if (mark.line >= 0) return file_ + ":" + std::to_string(mark.line + 1) + ": ";
  return file_ + ": ";
}

void MapReader::fail(const std::string& key, const std::string& what) const {
  const YAML::Node at = has(key) ? node_[key] : node_;
  throw YamlError(where(at) + "field '" + field_path(key) + "': " + what);
}

bool MapReader::has(const std::string& key) const { return static_cast<bool>(node_[key]); }

YAML::Node MapReader::require(const std::string& key) {
  YAML::Node value = node_[key];
  if (!value) throw YamlError(where(node_) + "field '" + field_path(key) + "': missing (required)");
  consumed_.insert(key);
  return value;
}

double MapReader::finite_scalar(const YAML::Node& value, const std::string& fpath) const {
  if (!value.IsScalar()) {
    throw YamlError(where(value) + "field '" + fpath + "': expected a number, found " + describe(value));
  }
  const std::string& text = value.Scalar();
  double parsed = 0.0;
  const char* begin = text.data();
  const char* end = text.data() + text.size();
  if (!text.empty() && *begin == '+') ++begin;
  const auto [ptr, ec] = std::from_chars(begin, end, parsed);
  if (ec != std::errc() || ptr != end || text.empty()) {
    throw YamlError(where(value) + "field '" + fpath + "': expected a number, found '" + text + "'");
  }
  if (!std::isfinite(parsed)) {
    throw YamlError(where(value) + "field '" + fpath + "': expected a finite number, found '" + text + "'");
  }
  return parsed;
}

double MapReader::number(const std::string& key) { return finite_scalar(require(key), field_path(key)); }

double MapReader::positive(const std::string& key) {
  const YAML::Node value = require(key);
  const double v = finite_scalar(value, field_path(key));
  if (!(v > 0.0)) {
    throw YamlError(where(value) + "field '" + field_path(key) + "': expected a positive number, found '" +
                    value.Scalar() + "'");
  }
  return v;
}

double MapReader::non_negative(const std::string& key) {
  const YAML::Node value = require(key);
  const double v = finite_scalar(value, field_path(key));
  if (v < 0.0) {
    throw YamlError(where(value) + "field '" + field_path(key) + "': expected a number >= 0, found '" + value.Scalar() +
                    "'");
  }
  return v;
}

int MapReader::integer(const std::string& key, int min_value, int max_value) {
  const YAML::Node value = require(key);
  const std::string expected =
      "expected an integer in [" + std::to_string(min_value) + ", " + std::to_string(max_value) + "]";
  if (!value.IsScalar()) {
    throw YamlError(where(value) + "field '" + field_path(key) + "': " + expected + ", found " + describe(value));
  }
  const std::string& text = value.Scalar();
  long long parsed = 0;
  const auto [ptr, ec] = std::from_chars(text.data(), text.data() + text.size(), parsed);
  if (ec != std::errc() || ptr != text.data() + text.size() || text.empty() || parsed < min_value ||
      parsed > max_value) {
    throw YamlError(where(value) + "field '" + field_path(key) + "': " + expected + ", found '" + text + "'");
  }
  return static_cast<int>(parsed);
}

double MapReader::in_range(const std::string& key, double min_value, double max_value) {
  const YAML::Node value = require(key);
  const double v = finite_scalar(value, field_path(key));
  if (!(v >= min_value && v <= max_value)) {
    throw YamlError(where(value) + "field '" + field_path(key) + "': expected a number in [" +
                    format_double(min_value) + ", " + format_double(max_value) + "], found '" + value.Scalar() + "'");
  }
  return v;
}

std::int64_t MapReader::duration_ms(const std::string& key, double min_ms, double max_ms) {
  return static_cast<std::int64_t>(std::llround(in_range(key, min_ms, max_ms) * 1e6));
}

bool MapReader::boolean(const std::string& key) {
  const YAML::Node value = require(key);
  if (value.IsScalar()) {
    const std::string& t = value.Scalar();
    if (t == "true") return true;
    if (t == "false") return false;
  }
  throw YamlError(where(value) + "field '" + field_path(key) + "': expected true or false, found " + describe(value));
}

std::string MapReader::string(const std::string& key) {
  const YAML::Node value = require(key);
  if (!value.IsScalar()) {
    throw YamlError(where(value) + "field '" + field_path(key) + "': expected a string, found " + describe(value));
  }
  return value.Scalar();
}

std::string MapReader::choice(const std::string& key, const std::vector<std::string>& allowed) {
  const YAML::Node value = require(key);
  if (value.IsScalar()) {
    for (const auto& a : allowed) {
      if (value.Scalar() == a) return a;
    }
  }
  std::string list;
  for (const auto& a : allowed) list += (list.empty() ? "" : ", ") + a;
  throw YamlError(where(value) + "field '" + field_path(key) + "': expected one of " + list + "; found " +
                  describe(value));
}

std::vector<double> MapReader::numbers(const std::string& key, std::size_t count) {
  const YAML::Node value = require(key);
  if (!value.IsSequence() || value.size() != count) {
    throw YamlError(where(value) + "field '" + field_path(key) + "': expected a sequence of " + std::to_string(count) +
                    " numbers, found " + describe(value));
  }
  std::vector<double> out;
  out.reserve(count);
  for (std::size_t i = 0; i < count; ++i) {
    out.push_back(finite_scalar(value[i], field_path(key) + "[" + std::to_string(i) + "]"));
  }
  return out;
}

std::vector<double> MapReader::matrix(const std::string& key, std::size_t rows, std::size_t cols) {
  const YAML::Node value = require(key);
  const std::string shape = std::to_string(rows) + " rows of " + std::to_string(cols) + " numbers";
  if (!value.IsSequence() || value.size() != rows) {
    throw YamlError(where(value) + "field '" + field_path(key) + "': expected " + shape + ", found " + describe(value));
  }
  std::vector<double> out;
  out.reserve(rows * cols);
  for (std::size_t r = 0; r < rows; ++r) {
    const YAML::Node row = value[r];
    const std::string row_path = field_path(key) + "[" + std::to_string(r) + "]";
    if (!row.IsSequence() || row.size() != cols) {
      throw YamlError(where(row) + "field '" + row_path + "': expected " + std::to_string(cols) + " numbers, found " +
                      describe(row));
    }
    for (std::size_t c = 0; c < cols; ++c) {
      out.push_back(finite_scalar(row[c], row_path + "[" + std::to_string(c) + "]"));
    }
  }
  return out;
}

MapReader MapReader::map(const std::string& key) { return MapReader(require(key), field_path(key), file_); }

void MapReader::finish() const {
  std::string unknown;
  YAML::Node first;
  // yaml-cpp keeps one of two equal keys without a word; a repeated key is an error here.
  std::map<std::string, int> seen_line;
  for (const auto& kv : node_) {
    const std::string k = kv.first.as<std::string>();
    const int line = kv.first.Mark().line + 1;
    if (const auto it = seen_line.find(k); it != seen_line.end()) {
      throw YamlError(where(kv.first) + "field '" + field_path(k) + "' appears twice (lines " +
                      std::to_string(it->second) + " and " + std::to_string(line) + ")");
    }
    seen_line[k] = line;
    if (consumed_.count(k) == 0) {
      if (unknown.empty()) first = kv.first;
      unknown += (unknown.empty() ? "'" : ", '") + field_path(k) + "'";
    }
  }
  if (!unknown.empty()) {
    throw YamlError(where(first) + "unknown field " + unknown + " (check the spelling; unknown keys are errors)");
  }
}

YAML::Node parse_yaml(const std::string& text, const std::string& file) {
  try {
    return YAML::Load(text);
  } catch (const YAML::Exception& e) {
    const std::string line = e.mark.line >= 0 ? std::to_string(e.mark.line + 1) + ":" : "";
    throw YamlError(file + ":" + line + " not valid YAML: " + e.msg);
  }
}

std::string read_text_file(const std::string& path) {
  std::string text;
  if (const Status st = core::read_file(path, &text); !st.is_ok()) throw YamlError(st.message());
  return text;
}

std::string format_double(double value) {
  char buf[32];
  const auto [ptr, ec] = std::to_chars(buf, buf + sizeof buf, value);
  if (ec != std::errc()) return "nan";
  return std::string(buf, ptr);
}

}  // namespace pointact::config
