// The one JSON writer of pointact: a streaming writer (objects, arrays, numbers, strings) for reports,
// and json_quote for the strings other writers embed (device-model metadata, safetensors headers).
// Every string is escaped, control characters included; a non-finite number is written as null.
#pragma once

#include <cmath>
#include <cstdio>
#include <string>
#include <vector>

namespace pointact::core {

/// `s` as a JSON string literal, quotes included.
std::string json_quote(const std::string& s);

class JsonWriter {
 public:
  JsonWriter& begin_object(const char* key = nullptr) { return open(key, '{'); }
  JsonWriter& end_object() { return close('}'); }
  JsonWriter& begin_array(const char* key = nullptr) { return open(key, '['); }
  JsonWriter& end_array() { return close(']'); }
  JsonWriter& num(const char* key, double v) {
    prefix(key);
    if (!std::isfinite(v)) {
      out_ += "null";  // JSON has no NaN/Inf; a missing figure is null, never a made-up number
    } else {
      char b[40];
      std::snprintf(b, sizeof b, "%.6g", v);
      out_ += b;
    }
    return *this;
  }
  JsonWriter& integer(const char* key, long long v) {
    prefix(key);
    out_ += std::to_string(v);
    return *this;
  }
  JsonWriter& boolean(const char* key, bool v) {
    prefix(key);
    out_ += v ? "true" : "false";
    return *this;
  }
  JsonWriter& str(const char* key, const std::string& v) {
    prefix(key);
    out_ += json_quote(v);
    return *this;
  }
  const std::string& text() const { return out_; }

 private:
  JsonWriter& open(const char* key, char c) {
    prefix(key);
    out_ += c;
    first_.push_back(true);
    return *this;
  }
  JsonWriter& close(char c) {
    first_.pop_back();
    out_ += '\n';
    out_.append(2 * first_.size(), ' ');
    out_ += c;
    return *this;
  }
  void prefix(const char* key) {
    if (!first_.empty()) {
      if (!first_.back()) out_ += ',';
      first_.back() = false;
      out_ += '\n';
      out_.append(2 * first_.size(), ' ');
    }
    if (key != nullptr) {
      out_ += json_quote(key);
      out_ += ": ";
    }
  }
  std::string out_;
  std::vector<bool> first_;
};

}  // namespace pointact::core
