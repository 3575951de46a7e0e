#include "pointact/convert/statistics_json.h"

#include <cctype>

#include "pointact/core/json_writer.h"
#include "pointact/models/safetensors.h"

namespace pointact::convert {

std::string to_json(const YAML::Node& n) {
  switch (n.Type()) {
    case YAML::NodeType::Map: {
      std::string s = "{";
      bool first = true;
      for (const auto& kv : n) {
        // Appends, not "literal" + std::string (GCC 12 -O3 reports a false -Wrestrict on that).
        s.append(first ? "" : ",").append(core::json_quote(kv.first.as<std::string>())).append(":");
        s.append(to_json(kv.second));
        first = false;
      }
      return s + "}";
    }
    case YAML::NodeType::Sequence: {
      std::string s = "[";
      for (std::size_t i = 0; i < n.size(); ++i) s.append(i ? "," : "").append(to_json(n[i]));
      return s + "]";
    }
    case YAML::NodeType::Scalar: {
      // Only JSON's own number grammar passes unquoted (no nan, inf, hex or ".5"); true/false stay booleans.
      const std::string& t = n.Scalar();
      if (t == "true" || t == "false") return t;
      std::size_t i = 0;
      if (i < t.size() && t[i] == '-') ++i;
      const std::size_t int_start = i;
      while (i < t.size() && std::isdigit(static_cast<unsigned char>(t[i]))) ++i;
      bool number = i > int_start && !(t[int_start] == '0' && i - int_start > 1);
      if (number && i < t.size() && t[i] == '.') {
        const std::size_t f = ++i;
        while (i < t.size() && std::isdigit(static_cast<unsigned char>(t[i]))) ++i;
        number = i > f;
      }
      if (number && i < t.size() && (t[i] == 'e' || t[i] == 'E')) {
        ++i;
        if (i < t.size() && (t[i] == '+' || t[i] == '-')) ++i;
        const std::size_t e = i;
        while (i < t.size() && std::isdigit(static_cast<unsigned char>(t[i]))) ++i;
        number = i > e;
      }
      return number && i == t.size() ? t : core::json_quote(t);
    }
    default:
      return "null";
  }
}

}  // namespace pointact::convert
