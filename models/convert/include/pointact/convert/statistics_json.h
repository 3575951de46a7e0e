// GR00T's statistics.json entries re-emitted as compact JSON for the device model's metadata: numbers
// stay numbers (only JSON's own number grammar), true/false stay booleans, everything else is quoted.
#pragma once

#include <yaml-cpp/yaml.h>

#include <string>

namespace pointact::convert {

std::string to_json(const YAML::Node& node);

}  // namespace pointact::convert
