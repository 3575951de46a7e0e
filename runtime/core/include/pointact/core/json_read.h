// The one JSON reader (safetensors headers and indexes, device-model metadata, checkpoint configs and
// statistics): nlohmann-json, stricter than RFC 8259 where leniency could be exploited. A key repeated
// in one object is an error (RFC 8259 leaves it undefined; nlohmann keeps the last, another reader the
// first), and so is a NUL in a string (C consumers would see a shorter string than the checker did).
#pragma once

#include <nlohmann/json.hpp>
#include <stdexcept>
#include <string>
#include <string_view>

#include "pointact/core/status.h"

namespace pointact::core {

/// Objects keep their keys in file order: GR00T's statistics concatenate their keys in that order.
using Json = nlohmann::ordered_json;

/// Parses `text` as one JSON value; an error names `where` and, for a syntax error, the byte offset.
Status parse_json(std::string_view text, const std::string& where, Json* out);

/// Reads the file and parses it as above.
Status read_json_file(const std::string& path, Json* out);

/// Typed field access for readers of one document: each throws JsonFieldError naming `path.key`
/// (missing, or of the wrong type), which the reader turns into its Status at one catch.
struct JsonFieldError : std::runtime_error {
  using std::runtime_error::runtime_error;
};
const Json& json_field(const Json& j, const std::string& path, const char* key);
/// A JSON integer within int's range: 3.0, 3.5 and "3" are refused.
int json_int(const Json& j, const std::string& path, const char* key);
/// A JSON string; with `required` false, a missing key gives "".
std::string json_string(const Json& j, const std::string& path, const char* key, bool required = true);

}  // namespace pointact::core
