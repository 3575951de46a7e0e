#include "pointact/models/device_model.h"

#include <cmath>
#include <cstdio>
#include <string>
#include <utility>

#include "pointact/core/json_read.h"
#include "pointact/core/json_writer.h"
#include "pointact/kernels/attention.h"

namespace pointact::models {

namespace {

constexpr const char* kFormat = "pointact-device-model";
constexpr int kFormatVersion = 1;
// No robot quantity in SI units comes near this; larger statistics are a broken file, not a robot.
constexpr double kMaxStatistic = 1e6;

using core::json_field;
using core::json_int;
using core::json_string;

Status read_group(const core::Json& group, const char* name, std::vector<double>* lo, std::vector<double>* hi) {
  lo->clear();
  hi->clear();
  if (!group.is_object() || group.empty()) {
    return Status::error(StatusCode::kFormat, "normalization.%s: missing or empty", name);
  }
  for (const auto& [key, stats] : group.items()) {
    const bool lists = stats.is_object() && stats.contains("min") && stats.contains("max") && stats["min"].is_array() &&
                       stats["max"].is_array();
    if (!lists || stats["min"].size() != stats["max"].size() || stats["min"].empty()) {
      return Status::error(StatusCode::kFormat, "normalization.%s.%s: needs non-empty min and max lists of one length",
                           name, key.c_str());
    }
    const core::Json& mn = stats["min"];
    const core::Json& mx = stats["max"];
    for (std::size_t i = 0; i < mn.size(); ++i) {
      if (!mn[i].is_number() || !mx[i].is_number()) {
        return Status::error(StatusCode::kFormat, "normalization.%s.%s: entry %zu of min or max is not a number", name,
                             key.c_str(), i);
      }
      lo->push_back(mn[i].get<double>());
      hi->push_back(mx[i].get<double>());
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

Status parse_normalization_node(const core::Json& n, Normalization* out) {
  if (!n.is_object()) return Status::error(StatusCode::kFormat, "no 'normalization' statistics");
  POINTACT_RETURN_IF_ERROR(
      read_group(n.contains("state") ? n["state"] : core::Json(), "state", &out->state_min, &out->state_max));
  return read_group(n.contains("action") ? n["action"] : core::Json(), "action", &out->action_min, &out->action_max);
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

Status check_pi05_dims(const Pi05Dims& d, const std::string& where) {
  struct Range {
    const char* name;
    int value, lo, hi;
  };
  const Range ranges[] = {
      {"width", d.width, 2, 65536},
      {"depth", d.depth, 1, 1024},
      {"ffn", d.ffn, 1, 262144},
      {"heads", d.heads, 1, 1024},
      {"kv_heads", d.kv_heads, 1, d.heads > 0 ? d.heads : 1},
      {"head_dim", d.head_dim, 2, 4096},
      {"action_dim", d.action_dim, 1, 4096},
      {"horizon", d.horizon, 1, kernels::kMaxAttentionQueries},
      {"num_steps", d.num_steps, 1, 1000},
      {"spatial_hidden", d.spatial_hidden, 0, 65536},
  };
  for (const Range& r : ranges) {
    if (r.value < r.lo || r.value > r.hi) {
      return Status::error(StatusCode::kFormat, "%s: %s = %d outside [%d, %d]", where.c_str(), r.name, r.value, r.lo,
                           r.hi);
    }
  }
  if (d.width % 2 != 0 || d.head_dim % 2 != 0) {
    return Status::error(StatusCode::kFormat,
                         "%s: width and head_dim must be even (the time sinusoid and RoPE have two halves)",
                         where.c_str());
  }
  if (d.heads % d.kv_heads != 0) {
    return Status::error(StatusCode::kFormat, "%s: %d query heads cannot share %d KV heads evenly", where.c_str(),
                         d.heads, d.kv_heads);
  }
  if (!(d.min_period > 0 && d.max_period >= d.min_period && d.max_period < 1e9)) {
    return Status::error(StatusCode::kFormat, "%s: time sinusoid periods [%g, %g] must satisfy 0 < min <= max",
                         where.c_str(), d.min_period, d.max_period);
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
  core::Json j;
  POINTACT_RETURN_IF_ERROR(core::parse_json(statistics_json, "statistics", &j));
  return parse_normalization_node(j, out);
}

Status parse_device_model_metadata(const std::string& json, const std::string& where, DeviceModelInfo* out) {
  core::Json meta;
  POINTACT_RETURN_IF_ERROR(core::parse_json(json, where + ": metadata", &meta));
  try {
    if (!meta.is_object() || !meta.contains("format") || meta["format"] != kFormat ||
        !meta.contains("format_version") || meta["format_version"] != kFormatVersion) {
      return Status::error(StatusCode::kFormat, "%s: not a format-%d pointact device model", where.c_str(),
                           kFormatVersion);
    }
    const std::string arch = json_string(meta, "metadata", "architecture");
    if (arch != kArchitectureGr00t && arch != kArchitecturePi05) {
      return Status::error(StatusCode::kFormat, "%s: architecture '%s' is neither %s nor %s", where.c_str(),
                           arch.c_str(), kArchitectureGr00t, kArchitecturePi05);
    }
    out->architecture = arch;
    const core::Json& dm = json_field(meta, "metadata", "dims");
    const std::string dp = "metadata.dims";
    const bool pi05 = arch == kArchitecturePi05;
    if (pi05) {
      Pi05Dims& e = out->pi05;
      e.width = json_int(dm, dp, "width");
      e.depth = json_int(dm, dp, "depth");
      e.ffn = json_int(dm, dp, "ffn");
      e.heads = json_int(dm, dp, "heads");
      e.kv_heads = json_int(dm, dp, "kv_heads");
      e.head_dim = json_int(dm, dp, "head_dim");
      e.action_dim = json_int(dm, dp, "action_dim");
      e.horizon = json_int(dm, dp, "horizon");
      e.num_steps = json_int(dm, dp, "num_steps");
      const core::Json& mn = json_field(dm, dp, "min_period");
      const core::Json& mx = json_field(dm, dp, "max_period");
      if (!mn.is_number() || !mx.is_number()) throw core::JsonFieldError("metadata.dims.min_period / max_period");
      e.min_period = mn.get<double>();
      e.max_period = mx.get<double>();
    }
    HeadDims& d = out->dims;
    if (!pi05) {
      d.hidden = json_int(dm, dp, "hidden");
      d.heads = json_int(dm, dp, "heads");
      d.head_dim = json_int(dm, dp, "head_dim");
      d.ffn = json_int(dm, dp, "ffn");
      d.vl_width = json_int(dm, dp, "vl_width");
      d.layers = json_int(dm, dp, "layers");
      d.out_dim = json_int(dm, dp, "out_dim");
      d.state_dim = json_int(dm, dp, "state_dim");
      d.action_dim = json_int(dm, dp, "action_dim");
      d.state_hidden = json_int(dm, dp, "state_hidden");
      d.decoder_hidden = json_int(dm, dp, "decoder_hidden");
      d.timestep_in = json_int(dm, dp, "timestep_in");
      d.horizon = json_int(dm, dp, "horizon");
      d.num_steps = json_int(dm, dp, "num_steps");
      d.num_buckets = json_int(dm, dp, "num_buckets");
    }
    const core::Json& sp = json_field(meta, "metadata", "spatial_mlp");
    const core::Json& present = json_field(sp, "metadata.spatial_mlp", "present");
    if (!present.is_boolean()) throw core::JsonFieldError("metadata.spatial_mlp.present is not true or false");
    (pi05 ? out->pi05.spatial_hidden : d.spatial_hidden) =
        present.get<bool>() ? json_int(sp, "metadata.spatial_mlp", "hidden") : 0;
    out->injection.assign(1, "none");
    if (sp.contains("injection") && sp["injection"].is_array()) {
      out->injection.clear();
      for (const auto& e : sp["injection"]) {
        if (!e.is_string())
          throw core::JsonFieldError("metadata.spatial_mlp.injection holds a non-string: " + e.dump());
        out->injection.push_back(e.get<std::string>());
      }
    }
    const core::Json& emb = json_field(meta, "metadata", "embodiment");
    out->embodiment_id = json_int(emb, "metadata.embodiment", "id");
    out->embodiment_tag = json_string(emb, "metadata.embodiment", "tag", false);
    out->quantization = meta.contains("quantization")
                            ? json_string(meta["quantization"], "metadata.quantization", "scheme", false)
                            : "";
    if (meta.contains("source")) {
      out->source_path = json_string(meta["source"], "metadata.source", "path", false);
      out->source_sha256 = json_string(meta["source"], "metadata.source", "sha256", false);
    }
    Status st = parse_normalization_node(meta.contains("normalization") ? meta["normalization"] : core::Json(),
                                         &out->normalization);
    if (!st.is_ok()) return st.prefix("%s: ", where.c_str());
  } catch (const core::JsonFieldError& e) {
    return Status::error(StatusCode::kFormat, "%s: missing or malformed field: %s", where.c_str(), e.what());
  }
  return out->architecture == kArchitecturePi05 ? check_pi05_dims(out->pi05, where) : check_head_dims(out->dims, where);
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
  const Pi05Dims& e = m.pi05;
  const bool pi05 = m.architecture == kArchitecturePi05;
  std::string s;
  // Appends only (no "literal" + std::string temporaries: GCC 12 at -O3 reports a false -Wrestrict there).
  auto add = [&s](const auto&... parts) { (s.append(parts), ...); };
  auto num = [](int v) { return std::to_string(v); };
  auto real = [](double v) {
    char buf[32];
    std::snprintf(buf, sizeof buf, "%.17g", v);
    return std::string(buf);
  };
  add("{\"format\":\"", kFormat, "\",\"format_version\":", num(kFormatVersion), ",\"architecture\":\"",
      pi05 ? kArchitecturePi05 : kArchitectureGr00t, "\",");
  if (pi05) {
    add("\"dims\":{\"width\":", num(e.width), ",\"depth\":", num(e.depth), ",\"ffn\":", num(e.ffn));
    add(",\"heads\":", num(e.heads), ",\"kv_heads\":", num(e.kv_heads), ",\"head_dim\":", num(e.head_dim));
    add(",\"action_dim\":", num(e.action_dim), ",\"horizon\":", num(e.horizon), ",\"num_steps\":", num(e.num_steps));
    add(",\"min_period\":", real(e.min_period), ",\"max_period\":", real(e.max_period), "},");
  } else {
    add("\"dims\":{\"hidden\":", num(d.hidden), ",\"heads\":", num(d.heads), ",\"head_dim\":", num(d.head_dim));
    add(",\"ffn\":", num(d.ffn), ",\"vl_width\":", num(d.vl_width), ",\"layers\":", num(d.layers));
    add(",\"out_dim\":", num(d.out_dim), ",\"state_dim\":", num(d.state_dim), ",\"action_dim\":", num(d.action_dim));
    add(",\"state_hidden\":", num(d.state_hidden), ",\"decoder_hidden\":", num(d.decoder_hidden));
    add(",\"timestep_in\":", num(d.timestep_in), ",\"horizon\":", num(d.horizon), ",\"num_steps\":", num(d.num_steps));
    add(",\"num_buckets\":", num(d.num_buckets), "},");
  }
  const int spatial_hidden = pi05 ? e.spatial_hidden : d.spatial_hidden;
  add("\"embodiment\":{\"tag\":", quote(m.embodiment_tag), ",\"id\":", num(m.embodiment_id), "},");
  add("\"spatial_mlp\":{\"present\":", spatial_hidden > 0 ? "true" : "false", ",\"hidden\":", num(spatial_hidden),
      ",\"input\":\"displacement d = p_target - p_gripper, metres, base frame\",\"injection\":[");
  for (std::size_t i = 0; i < m.injection.size(); ++i) add(i ? "," : "", quote(m.injection[i]));
  add("]},");
  add("\"quantization\":{\"scheme\":", quote(m.quantization), "},");
  add("\"normalization\":", m.normalization_json.empty() ? std::string("{}") : m.normalization_json, ",");
  add("\"source\":{\"path\":", quote(m.source_path), ",\"sha256\":", quote(m.source_sha256), "}}");
  return s;
}

}  // namespace pointact::models
