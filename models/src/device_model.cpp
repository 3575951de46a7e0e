#include "pointact/models/device_model.h"

#include <yaml-cpp/yaml.h>

#include <cmath>
#include <string>
#include <utility>

#include "pointact/core/json_writer.h"
#include "pointact/kernels/attention.h"

namespace pointact::models {

namespace {

constexpr const char* kFormat = "pointact-device-model";
constexpr int kFormatVersion = 1;
constexpr const char* kArchitecture = "gr00t_n1.6";
// No robot quantity in SI units comes near this; larger statistics are a broken file, not a robot.
constexpr double kMaxStatistic = 1e6;

Status read_group(const YAML::Node& group, const char* name, std::vector<double>* lo, std::vector<double>* hi) {
  lo->clear();
  hi->clear();
  if (!group.IsMap() || group.size() == 0) {
    return Status::error(StatusCode::kFormat, "normalization.%s: missing or empty", name);
  }
  for (const auto& kv : group) {
    const std::string key = kv.first.as<std::string>();
    const YAML::Node mn = kv.second["min"], mx = kv.second["max"];
    if (!mn.IsSequence() || !mx.IsSequence() || mn.size() != mx.size() || mn.size() == 0) {
      return Status::error(StatusCode::kFormat, "normalization.%s.%s: needs non-empty min and max lists of one length",
                           name, key.c_str());
    }
    for (std::size_t i = 0; i < mn.size(); ++i) {
      lo->push_back(mn[i].as<double>());
      hi->push_back(mx[i].as<double>());
      // Unnormalised actions are (y + 1) / 2 · (max − min) + min: statistics near DBL_MAX overflow to inf.
      const std::pair<const char*, double> bounds[] = {{"min", lo->back()}, {"max", hi->back()}};
      for (const auto& [which, v] : bounds) {
        if (!std::isfinite(v) || std::fabs(v) > kMaxStatistic) {
          return Status::error(StatusCode::kFormat,
                               "normalization.%s.%s: %s[%zu] = %g is not a finite number within ±%g", name, key.c_str(),
                               which, i, v, kMaxStatistic);
        }
      }
      // max == min is a constant dimension (real datasets have them): it normalises to 0.
      if (!(hi->back() >= lo->back())) {
        return Status::error(StatusCode::kFormat, "normalization.%s.%s: max < min at index %zu", name, key.c_str(), i);
      }
    }
  }
  return Status::ok();
}

Status parse_normalization_node(const YAML::Node& n, Normalization* out) {
  if (!n.IsMap()) return Status::error(StatusCode::kFormat, "no 'normalization' statistics");
  POINTACT_RETURN_IF_ERROR(read_group(n["state"], "state", &out->state_min, &out->state_max));
  return read_group(n["action"], "action", &out->action_min, &out->action_max);
}

std::string quote(const std::string& s) { return core::json_quote(s); }

}  // namespace

bool is_device_model(const Checkpoint& file) {
  return file.shards().size() == 1 && file.shards()[0]->metadata().count("pointact") != 0;
}

Status check_head_dims(const HeadDims& d, const std::string& where) {
  struct Range {
    const char* name;
    int value, lo, hi;
  };
  const Range ranges[] = {
      {"hidden", d.hidden, 2, 65536},
      {"heads", d.heads, 1, 1024},
      {"head_dim", d.head_dim, 1, 4096},
      {"ffn", d.ffn, 1, 262144},
      {"vl_width", d.vl_width, 1, 65536},
      {"layers", d.layers, 1, 1024},
      {"out_dim", d.out_dim, 1, 65536},
      {"state_dim", d.state_dim, 1, 4096},
      {"action_dim", d.action_dim, 1, 4096},
      {"state_hidden", d.state_hidden, 1, 65536},
      {"decoder_hidden", d.decoder_hidden, 1, 65536},
      {"timestep_in", d.timestep_in, 4, 65536},
      {"horizon", d.horizon, 1, kernels::kMaxAttentionQueries - 1},
      {"num_buckets", d.num_buckets, 1, 1000000},
      {"num_steps", d.num_steps, 1, d.num_buckets > 0 ? d.num_buckets : 1},
      {"spatial_hidden", d.spatial_hidden, 0, 65536},
  };
  for (const Range& r : ranges) {
    if (r.value < r.lo || r.value > r.hi) {
      return Status::error(StatusCode::kFormat, "%s: %s = %d outside [%d, %d]", where.c_str(), r.name, r.value, r.lo,
                           r.hi);
    }
  }
  if (d.hidden % 2 != 0 || d.timestep_in % 2 != 0) {
    return Status::error(StatusCode::kFormat,
                         "%s: hidden and timestep_in must be even (their sinusoids have two halves)", where.c_str());
  }
  if (d.heads * d.head_dim != d.hidden) {
    return Status::error(StatusCode::kFormat,
                         "%s: num_attention_heads × attention_head_dim = %d but the DiT is %d wide", where.c_str(),
                         d.heads * d.head_dim, d.hidden);
  }
  return Status::ok();
}

Status check_normalization(const Normalization& n) {
  const struct {
    const char* name;
    const std::vector<double>& lo;
    const std::vector<double>& hi;
  } groups[] = {{"state", n.state_min, n.state_max}, {"action", n.action_min, n.action_max}};
  for (const auto& g : groups) {
    if (g.lo.size() != g.hi.size()) {
      return Status::error(StatusCode::kInvalidArgument, "normalization.%s: %zu minima but %zu maxima", g.name,
                           g.lo.size(), g.hi.size());
    }
    for (std::size_t i = 0; i < g.lo.size(); ++i) {
      const double lo = g.lo[i], hi = g.hi[i];
      if (!std::isfinite(lo) || !std::isfinite(hi) || std::fabs(lo) > kMaxStatistic || std::fabs(hi) > kMaxStatistic ||
          !(lo <= hi)) {
        return Status::error(StatusCode::kInvalidArgument,
                             "normalization.%s[%zu]: [%g, %g] must be finite, within ±%g, with min <= max", g.name, i,
                             lo, hi, kMaxStatistic);
      }
    }
  }
  return Status::ok();
}

Status parse_normalization(const std::string& statistics_json, Normalization* out) {
  try {
    return parse_normalization_node(YAML::Load(statistics_json), out);
  } catch (const YAML::Exception& e) {
    return Status::error(StatusCode::kFormat, "malformed statistics: %s", e.what());
  }
}

Status parse_device_model_metadata(const std::string& json, const std::string& where, DeviceModelInfo* out) {
  try {
    const YAML::Node meta = YAML::Load(json);
    if (!meta["format"] || meta["format"].as<std::string>() != kFormat || !meta["format_version"] ||
        meta["format_version"].as<int>() != kFormatVersion) {
      return Status::error(StatusCode::kFormat, "%s: not a format-%d pointact device model", where.c_str(),
                           kFormatVersion);
    }
    const std::string arch = meta["architecture"].as<std::string>();
    if (arch != kArchitecture) {
      return Status::error(StatusCode::kFormat, "%s: architecture '%s' is not %s", where.c_str(), arch.c_str(),
                           kArchitecture);
    }
    const YAML::Node dm = meta["dims"];
    HeadDims& d = out->dims;
    d.hidden = dm["hidden"].as<int>();
    d.heads = dm["heads"].as<int>();
    d.head_dim = dm["head_dim"].as<int>();
    d.ffn = dm["ffn"].as<int>();
    d.vl_width = dm["vl_width"].as<int>();
    d.layers = dm["layers"].as<int>();
    d.out_dim = dm["out_dim"].as<int>();
    d.state_dim = dm["state_dim"].as<int>();
    d.action_dim = dm["action_dim"].as<int>();
    d.state_hidden = dm["state_hidden"].as<int>();
    d.decoder_hidden = dm["decoder_hidden"].as<int>();
    d.timestep_in = dm["timestep_in"].as<int>();
    d.horizon = dm["horizon"].as<int>();
    d.num_steps = dm["num_steps"].as<int>();
    d.num_buckets = dm["num_buckets"].as<int>();
    const YAML::Node sp = meta["spatial_mlp"];
    d.spatial_hidden = sp["present"].as<bool>() ? sp["hidden"].as<int>() : 0;
    out->injection.assign(1, "none");
    if (const YAML::Node inj = sp["injection"]; inj && inj.IsSequence()) {
      out->injection.clear();
      for (const auto& e : inj) out->injection.push_back(e.as<std::string>());
    }
    out->embodiment_id = meta["embodiment"]["id"].as<int>();
    out->embodiment_tag = meta["embodiment"]["tag"] ? meta["embodiment"]["tag"].as<std::string>() : "";
    out->quantization =
        meta["quantization"] && meta["quantization"]["scheme"] ? meta["quantization"]["scheme"].as<std::string>() : "";
    if (meta["source"]) {
      out->source_path = meta["source"]["path"] ? meta["source"]["path"].as<std::string>() : "";
      out->source_sha256 = meta["source"]["sha256"] ? meta["source"]["sha256"].as<std::string>() : "";
    }
    Status st = parse_normalization_node(meta["normalization"], &out->normalization);
    if (!st.is_ok()) return st.prefix("%s: ", where.c_str());
  } catch (const YAML::Exception& e) {
    return Status::error(StatusCode::kFormat, "%s: missing or malformed field (%s)", where.c_str(), e.what());
  }
  return check_head_dims(out->dims, where);
}

Status open_device_model(const std::string& path, DeviceModel* out) {
  std::string err;
  out->tensors = Checkpoint::open(path, &err);
  if (!out->tensors) return Status::error(StatusCode::kNotFound, "%s", err.c_str());
  out->path = path;
  if (!is_device_model(*out->tensors)) {
    return Status::error(StatusCode::kFormat,
                         "%s: not a pointact device model (no 'pointact' metadata); convert the checkpoint with "
                         "pointact-convert first",
                         path.c_str());
  }
  return parse_device_model_metadata(out->tensors->shards()[0]->metadata().at("pointact"),
                                     path + " (metadata 'pointact')", &out->info);
}

std::string device_model_metadata(const DeviceModelInfo& m) {
  const HeadDims& d = m.dims;
  std::string s;
  // Appends only (no "literal" + std::string temporaries: GCC 12 at -O3 reports a false -Wrestrict there).
  auto add = [&s](const auto&... parts) { (s.append(parts), ...); };
  auto num = [](int v) { return std::to_string(v); };
  add("{\"format\":\"", kFormat, "\",\"format_version\":", num(kFormatVersion), ",\"architecture\":\"", kArchitecture,
      "\",");
  add("\"dims\":{\"hidden\":", num(d.hidden), ",\"heads\":", num(d.heads), ",\"head_dim\":", num(d.head_dim));
  add(",\"ffn\":", num(d.ffn), ",\"vl_width\":", num(d.vl_width), ",\"layers\":", num(d.layers));
  add(",\"out_dim\":", num(d.out_dim), ",\"state_dim\":", num(d.state_dim), ",\"action_dim\":", num(d.action_dim));
  add(",\"state_hidden\":", num(d.state_hidden), ",\"decoder_hidden\":", num(d.decoder_hidden));
  add(",\"timestep_in\":", num(d.timestep_in), ",\"horizon\":", num(d.horizon), ",\"num_steps\":", num(d.num_steps));
  add(",\"num_buckets\":", num(d.num_buckets), "},");
  add("\"embodiment\":{\"tag\":", quote(m.embodiment_tag), ",\"id\":", num(m.embodiment_id), "},");
  add("\"spatial_mlp\":{\"present\":", d.spatial_hidden > 0 ? "true" : "false", ",\"hidden\":", num(d.spatial_hidden),
      ",\"input\":\"displacement d = p_target - p_gripper, metres, base frame\",\"injection\":[");
  for (std::size_t i = 0; i < m.injection.size(); ++i) add(i ? "," : "", quote(m.injection[i]));
  add("]},");
  add("\"quantization\":{\"scheme\":", quote(m.quantization), "},");
  add("\"normalization\":", m.normalization_json.empty() ? std::string("{}") : m.normalization_json, ",");
  add("\"source\":{\"path\":", quote(m.source_path), ",\"sha256\":", quote(m.source_sha256), "}}");
  return s;
}

}  // namespace pointact::models
