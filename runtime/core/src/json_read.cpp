#include "pointact/core/json_read.h"

#include <cstdint>
#include <set>
#include <vector>

#include "pointact/core/file_io.h"

namespace pointact::core {
namespace {

struct Refused {
  std::string why;
};

bool has_nul(const std::string& s) { return s.find('\0') != std::string::npos; }

}  // namespace

Status parse_json(std::string_view text, const std::string& where, Json* out) {
  // One set of keys per object being parsed; the callback sees every key before its value.
  std::vector<std::set<std::string>> keys;
  const Json::parser_callback_t strict = [&keys](int /*depth*/, Json::parse_event_t event, Json& parsed) {
    using E = Json::parse_event_t;
    switch (event) {
      case E::object_start:
        keys.emplace_back();
        break;
      case E::object_end:
        keys.pop_back();
        break;
      case E::key: {
        const auto& k = parsed.get_ref<const std::string&>();
        if (has_nul(k)) throw Refused{"a key holds a NUL character (\\u0000)"};
        if (!keys.back().insert(k).second) throw Refused{"key \"" + k + "\" appears twice in one object"};
        break;
      }
      case E::value:
        if (parsed.is_string() && has_nul(parsed.get_ref<const std::string&>())) {
          throw Refused{"a string holds a NUL character (\\u0000)"};
        }
        break;
      default:
        break;
    }
    return true;
  };
  try {
    *out = Json::parse(text.begin(), text.end(), strict);
  } catch (const Refused& r) {
    return Status::error(StatusCode::kFormat, "%s: %s", where.c_str(), r.why.c_str());
  } catch (const Json::exception& e) {
    return Status::error(StatusCode::kFormat, "%s: not valid JSON: %s", where.c_str(), e.what());
  }
  return Status::ok();
}

Status read_json_file(const std::string& path, Json* out) {
  std::string text;
  POINTACT_RETURN_IF_ERROR(read_file(path, &text));
  return parse_json(text, path, out);
}

const Json& json_field(const Json& j, const std::string& path, const char* key) {
  if (!j.is_object() || !j.contains(key)) throw JsonFieldError(path + "." + key + " is missing");
  return j[key];
}

int json_int(const Json& j, const std::string& path, const char* key) {
  const Json& v = json_field(j, path, key);
  const bool in_range = v.is_number_unsigned() ? v.get<std::uint64_t>() <= INT32_MAX
                                               : v.is_number_integer() && v.get<std::int64_t>() >= INT32_MIN &&
                                                     v.get<std::int64_t>() <= INT32_MAX;
  if (!in_range) throw JsonFieldError(path + "." + key + " is not an integer within ±2^31: " + v.dump());
  return v.get<int>();
}

std::string json_string(const Json& j, const std::string& path, const char* key, bool required) {
  if (!required && (!j.is_object() || !j.contains(key))) return "";
  const Json& v = json_field(j, path, key);
  if (!v.is_string()) throw JsonFieldError(path + "." + key + " is not a string: " + v.dump());
  return v.get<std::string>();
}

}  // namespace pointact::core
