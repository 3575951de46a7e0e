#include "pointact/pipeline/normalization.h"

#include <yaml-cpp/yaml.h>

#include "pointact/models/safetensors.h"

namespace pointact::pipeline {

namespace {
std::string read_group(const YAML::Node& group, const char* name, std::vector<double>* lo, std::vector<double>* hi) {
  lo->clear();
  hi->clear();
  if (!group.IsMap() || group.size() == 0) return std::string("normalization.") + name + ": missing or empty";
  for (const auto& kv : group) {
    const std::string key = kv.first.as<std::string>();
    const YAML::Node mn = kv.second["min"], mx = kv.second["max"];
    if (!mn.IsSequence() || !mx.IsSequence() || mn.size() != mx.size() || mn.size() == 0) {
      return std::string("normalization.") + name + "." + key + ": needs non-empty min and max lists of one length";
    }
    for (std::size_t i = 0; i < mn.size(); ++i) {
      lo->push_back(mn[i].as<double>());
      hi->push_back(mx[i].as<double>());
      if (!(hi->back() >= lo->back())) {
        return std::string("normalization.") + name + "." + key + ": max < min at index " + std::to_string(i);
      }
    }
  }
  return "";
}
}  // namespace

Status parse_normalization(const std::string& json, Normalization* out) {
  try {
    const YAML::Node root = YAML::Load(json);
    const YAML::Node n = root["normalization"];
    if (!n.IsMap()) return Status::error(StatusCode::kFormat, "device model metadata has no 'normalization' statistics");
    std::string err = read_group(n["state"], "state", &out->state_min, &out->state_max);
    if (err.empty()) err = read_group(n["action"], "action", &out->action_min, &out->action_max);
    if (!err.empty()) return Status::error(StatusCode::kFormat, "%s", err.c_str());
    return Status::ok();
  } catch (const YAML::Exception& e) {
    return Status::error(StatusCode::kFormat, "malformed device model metadata: %s", e.what());
  }
}

Status load_normalization(const std::string& model_path, Normalization* out) {
  std::string err;
  auto file = models::SafetensorsFile::open(model_path, &err);
  if (!file) return Status::error(StatusCode::kNotFound, "%s", err.c_str());
  const auto it = file->metadata().find("pointact");
  if (it == file->metadata().end()) {
    return Status::error(StatusCode::kFormat,
                         "%s: not a pointact device model (no 'pointact' metadata); convert the checkpoint with "
                         "pointact-convert first",
                         model_path.c_str());
  }
  Status st = parse_normalization(it->second, out);
  if (!st.is_ok()) st.prefix("%s: ", model_path.c_str());
  return st;
}

}  // namespace pointact::pipeline
