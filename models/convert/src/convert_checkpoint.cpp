#include "pointact/convert/convert_checkpoint.h"

#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <vector>

#include "pointact/convert/sha256.h"
#include "pointact/core/json_read.h"
#include "pointact/models/device_model.h"
#include "pointact/models/pi05_head.h"
#include "pointact/models/tensor_recorder.h"

namespace pointact::convert {

namespace {

using models::DType;

// Every tensor the loader reports, kept for the device model; quantisation errors for the report.
struct Recorder final : models::TensorRecorder {
  struct Owned {
    std::string name;
    DType dtype;
    std::vector<std::int64_t> shape;
    std::vector<unsigned char> bytes;
  };
  std::vector<Owned> tensors;
  std::vector<std::pair<std::string, double>> quant_error;  // relative Frobenius, per quantised linear
  bool progress = true;

  void tensor(const std::string& name, DType dtype, const std::vector<std::int64_t>& shape, const void* data,
              std::size_t bytes) override {
    Owned o{name, dtype, shape, std::vector<unsigned char>(bytes)};
    if (bytes > 0) std::memcpy(o.bytes.data(), data, bytes);
    tensors.push_back(std::move(o));
  }
  void quantised(const std::string& prefix, double relative_error) override {
    quant_error.emplace_back(prefix, relative_error);
  }
  void block_loaded(int index, int count) override {
    if (!progress) return;
    const int filled = 32 * (index + 1) / count;
    std::fprintf(stderr, "\r[%.*s%*s] block %d/%d", filled, "################################", 32 - filled, "",
                 index + 1, count);
    if (index + 1 == count) std::fprintf(stderr, "\n");
  }
};

// The embodiment by tag (embodiment_id.json: {"tag": id, ...}) or number; its tag must have statistics.
Status resolve_embodiment(const std::string& dir, const std::string& embodiment, const core::Json& ids,
                          const core::Json& stats, std::string* tag, int* id) {
  *id = -1;
  if (!ids.is_object()) return Status::error(StatusCode::kFormat, "%s/embodiment_id.json: not an object", dir.c_str());
  for (const auto& [name, value] : ids.items()) {
    if (!value.is_number_integer()) {
      return Status::error(StatusCode::kFormat, "%s/embodiment_id.json: '%s' is not an integer id", dir.c_str(),
                           name.c_str());
    }
    if (name == embodiment) {
      *tag = embodiment;
      *id = value.get<int>();
    }
  }
  if (*id < 0) {
    char* end = nullptr;
    const long v = std::strtol(embodiment.c_str(), &end, 10);
    if (embodiment.empty() || *end != '\0' || v < 0 || v > 1'000'000) {
      std::string known;
      for (const auto& [name, value] : ids.items()) known += (known.empty() ? "" : ", ") + name;
      return Status::error(StatusCode::kNotFound, "%s/embodiment_id.json: no embodiment '%s' (known: %s)", dir.c_str(),
                           embodiment.c_str(), known.c_str());
    }
    *id = static_cast<int>(v);
    for (const auto& [name, value] : ids.items()) {
      if (value.get<int>() == *id) *tag = name;
    }
  }
  if (tag->empty() || !stats.is_object() || !stats.contains(*tag)) {
    return Status::error(StatusCode::kNotFound, "%s/statistics.json: no statistics for embodiment '%s'", dir.c_str(),
                         (tag->empty() ? embodiment : *tag).c_str());
  }
  return Status::ok();
}

// The source's identity: SHA-256 over its safetensors files in order.
Status source_sha256(const std::string& dir, std::string* hex) {
  std::string err;
  auto ck = models::Checkpoint::open(dir, &err);
  if (!ck) return Status::error(StatusCode::kNotFound, "%s", err.c_str());
  Sha256 h;
  std::vector<char> buf(1 << 20);
  for (const auto& shard : ck->shards()) {
    std::FILE* f = std::fopen(shard->path().c_str(), "rb");
    if (f == nullptr) return Status::error(StatusCode::kIoError, "%s: cannot read", shard->path().c_str());
    std::size_t n;
    while ((n = std::fread(buf.data(), 1, buf.size(), f)) > 0) h.update(buf.data(), n);
    std::fclose(f);
  }
  *hex = h.hex_digest();
  return Status::ok();
}

// Writes the recorded tensors with `info` as the device model's metadata; *report (optional) gets one
// line per quantised linear and `summary`.
Status write_device_model(const Recorder& rec, const models::DeviceModelInfo& info, const std::string& path,
                          const std::string& summary, std::string* report) {
  std::vector<models::TensorToWrite> out;
  out.reserve(rec.tensors.size());
  for (const auto& t : rec.tensors) out.push_back({t.name, t.dtype, t.shape, t.bytes.data()});
  const std::string err = models::write_safetensors(path, out, {{"pointact", models::device_model_metadata(info)}});
  if (!err.empty()) return Status::error(StatusCode::kIoError, "%s", err.c_str());
  if (report != nullptr) {
    char line[256];
    for (const auto& [name, e] : rec.quant_error) {
      std::snprintf(line, sizeof line, "%-70s int8 error %.3f %%\n", name.c_str(), 100 * e);
      *report += line;
    }
    *report += std::to_string(out.size()) + " tensors, " + summary + "\n";
  }
  return Status::ok();
}

}  // namespace

Status convert_checkpoint(const ConvertOptions& o, std::string* report) {
  const std::string& dir = o.checkpoint_dir;
  core::Json ids, stats;
  POINTACT_RETURN_IF_ERROR(core::read_json_file(dir + "/embodiment_id.json", &ids));
  POINTACT_RETURN_IF_ERROR(core::read_json_file(dir + "/statistics.json", &stats));
  models::DeviceModelInfo info;
  POINTACT_RETURN_IF_ERROR(
      resolve_embodiment(dir, o.embodiment, ids, stats, &info.embodiment_tag, &info.embodiment_id));
  // The statistics first: a bad statistics.json is refused before the (long) weight conversion.
  info.normalization_json = stats[info.embodiment_tag].dump();
  POINTACT_RETURN_IF_ERROR(models::parse_normalization(info.normalization_json, &info.normalization));
  POINTACT_RETURN_IF_ERROR(source_sha256(dir, &info.source_sha256));
  info.source_path = dir;
  Recorder rec;
  rec.progress = o.progress;
  std::unique_ptr<models::Gr00tHead> head;
  POINTACT_RETURN_IF_ERROR(
      models::Gr00tHead::load_for_conversion(dir, info.embodiment_id, o.precision, o.spatial_mlp_path, &rec, &head));
  info.dims = head->dims();
  info.injection = {"all_blocks", "final_layer"};
  info.quantization = o.precision == models::Precision::kInt8
                          ? "int8 per-output-channel symmetric; W8A8 token linears, weight-only AdaLN"
                          : "none (fp32)";
  char summary[256];
  std::snprintf(summary, sizeof summary, "embodiment '%s' (id %d), source sha256 %s", info.embodiment_tag.c_str(),
                info.embodiment_id, info.source_sha256.c_str());
  return write_device_model(rec, info, o.out_path, summary, report);
}

namespace {

// openpi's norm_stats.json {"norm_stats": {"state": {q01, q99, ...}, "actions": {...}}} as the device model's
// statistics: {"state": {"state": {min, max}}, "action": {"actions": {min, max}}}, min = q01, max = q99.
Status pi05_statistics(const std::string& path, std::string* json) {
  core::Json ns;
  POINTACT_RETURN_IF_ERROR(core::read_json_file(path, &ns));
  if (!ns.is_object() || !ns.contains("norm_stats") || !ns["norm_stats"].is_object()) {
    return Status::error(StatusCode::kFormat, "%s: no 'norm_stats' object (openpi's norm_stats.json)", path.c_str());
  }
  const core::Json& n = ns["norm_stats"];
  core::Json out = core::Json::object();
  const std::pair<const char*, const char*> groups[] = {{"state", "state"}, {"actions", "action"}};
  for (const auto& [key, group] : groups) {
    if (!n.contains(key) || !n[key].is_object() || !n[key].contains("q01") || !n[key].contains("q99")) {
      return Status::error(StatusCode::kFormat, "%s: norm_stats.%s needs q01 and q99 (π0.5 normalises by quantiles)",
                           path.c_str(), key);
    }
    out[group][key] = {{"min", n[key]["q01"]}, {"max", n[key]["q99"]}};
  }
  *json = out.dump();
  return Status::ok();
}

}  // namespace

Status convert_pi05_checkpoint(const Pi05ConvertOptions& o, std::string* report) {
  const std::string& dir = o.checkpoint_dir;
  if (o.injection != "adarms_cond" && o.injection != "time_mlp_input") {
    return Status::error(StatusCode::kInvalidArgument, "injection '%s' is neither adarms_cond nor time_mlp_input",
                         o.injection.c_str());
  }
  models::DeviceModelInfo info;
  info.architecture = models::kArchitecturePi05;
  info.embodiment_tag = o.embodiment_tag;
  info.embodiment_id = 0;
  const std::string stats_path = o.norm_stats_path.empty() ? dir + "/norm_stats.json" : o.norm_stats_path;
  POINTACT_RETURN_IF_ERROR(pi05_statistics(stats_path, &info.normalization_json));
  POINTACT_RETURN_IF_ERROR(
      models::parse_normalization(info.normalization_json, &info.normalization).prefix("%s: ", stats_path.c_str()));
  POINTACT_RETURN_IF_ERROR(source_sha256(dir, &info.source_sha256));
  info.source_path = dir;
  Recorder rec;
  rec.progress = o.progress;
  std::unique_ptr<models::Pi05Head> head;
  POINTACT_RETURN_IF_ERROR(models::Pi05Head::load_for_conversion(dir, o.precision, o.spatial_mlp_path, &rec, &head));
  info.pi05 = head->dims();
  info.injection = {o.injection};
  info.quantization = o.precision == models::Precision::kInt8
                          ? "int8 per-output-channel symmetric; W8A8 token linears, weight-only adaRMS"
                          : "none (fp32)";
  char summary[512];
  std::snprintf(summary, sizeof summary, "π0.5 expert (%d layers), statistics %s, source sha256 %s", info.pi05.depth,
                stats_path.c_str(), info.source_sha256.c_str());
  return write_device_model(rec, info, o.out_path, summary, report);
}

}  // namespace pointact::convert
