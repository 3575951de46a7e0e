// pointact-convert's commands for a π0.5 action expert: convert (checkpoint → device model), inspect, and
// run (one chunk on recorded prefix K/V, the parity tool).
#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstring>
#include <vector>

#include "convert_args.h"
#include "pointact/convert/convert_checkpoint.h"
#include "pointact/kernels/isa.h"
#include "pointact/models/pi05_head.h"
#include "pointact/models/safetensors.h"
#include "run_inputs.h"

namespace pointact::tools {

namespace {

double now_s() { return std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch()).count(); }

}  // namespace

int pi05_main(const ConvertArgs& a) {
  if (a.cmd == "convert") {
    if (a.out.empty()) {
      std::fprintf(stderr, "pointact-convert convert: --out is required\n");
      return 2;
    }
    convert::Pi05ConvertOptions co;
    co.checkpoint_dir = a.checkpoint;
    co.norm_stats_path = a.norm_stats;
    if (!a.embodiment_arg.empty()) co.embodiment_tag = a.embodiment_arg;
    co.precision = a.int8 ? models::Precision::kInt8 : models::Precision::kFp32;
    co.spatial_mlp_path = a.spatial_mlp;
    co.injection = a.injection;
    co.out_path = a.out;
    std::fprintf(stderr, "converting π0.5 expert %s (%s) ...\n", a.checkpoint.c_str(), a.int8 ? "int8" : "fp32");
    const double c0 = now_s();
    std::string report;
    if (const Status st = convert::convert_pi05_checkpoint(co, &report); !st.is_ok()) {
      std::fprintf(stderr, "%s\n", st.message());
      return 1;
    }
    std::printf("%s", report.c_str());
    std::printf("wrote %s in %.1f s\n", a.out.c_str(), now_s() - c0);
    return 0;
  }
  const kernels::IsaChoice isa = kernels::choose_isa_from_env();
  if (isa.error != nullptr) {
    std::fprintf(stderr, "pointact-convert: %s\n", isa.error);
    return 2;
  }
  std::string err;
  std::unique_ptr<models::SafetensorsFile> in;
  int prefix = a.prefix_tokens;
  if (a.cmd == "run") {
    if (a.inputs.empty() || a.out.empty()) {
      std::fprintf(stderr, "pointact-convert run: --inputs and --out are required\n");
      return 2;
    }
    in = models::SafetensorsFile::open(a.inputs, &err);
    if (!in) {
      std::fprintf(stderr, "%s\n", err.c_str());
      return 1;
    }
    if (const auto* k = in->find("prefix_k"); k != nullptr && k->shape.size() == 3)
      prefix = static_cast<int>(k->shape[1]);
  }
  std::fprintf(stderr, "loading π0.5 expert %s (%s, %s) ...\n", a.checkpoint.c_str(), a.int8 ? "int8" : "fp32",
               kernels::isa_name(isa.isa));
  const double t0 = now_s();
  std::unique_ptr<models::Pi05Head> head;
  if (const Status st =
          models::Pi05Head::load(a.checkpoint, isa.isa, prefix, a.threads,
                                 a.int8 ? models::Precision::kInt8 : models::Precision::kFp32, &head, a.spatial_mlp);
      !st.is_ok()) {
    std::fprintf(stderr, "%s\n", st.message());
    return 1;
  }
  const auto& d = head->dims();
  std::fprintf(stderr, "loaded in %.1f s\n", now_s() - t0);
  if (a.cmd == "inspect") {
    std::printf("π0.5 action expert: %d layers, %d wide, %d query heads x %d sharing %d KV head(s), MLP %d (GeGLU)\n",
                d.depth, d.width, d.heads, d.head_dim, d.kv_heads, d.ffn);
    std::printf("action %d, horizon %d, %d Euler steps (t = 1 -> 0), spatial MLP %s (injection %s)\n", d.action_dim,
                d.horizon, d.num_steps,
                d.spatial_hidden > 0 ? ("hidden " + std::to_string(d.spatial_hidden)).c_str() : "absent",
                head->injection().c_str());
    std::printf("expert parameters: %lld (%.3f B), spatial MLP excluded\n", static_cast<long long>(head->parameters()),
                head->parameters() / 1e9);
    std::printf("packed weights: %.1f MB (%s), activations for %d prefix tokens, %d threads: %.2f MB\n",
                head->weight_bytes() / 1e6, a.int8 ? "int8" : "fp32", prefix, a.threads,
                head->activation_bytes() / 1e6);
    return 0;
  }
  const int kvw = d.kv_heads * d.head_dim;
  tools::RunInputs ri{in.get(), a.inputs};
  using models::DType;
  const auto* pk = ri.need("prefix_k", {DType::kF32, DType::kBF16, DType::kF16}, {d.depth, prefix, kvw});
  const auto* pv = ri.need("prefix_v", {DType::kF32, DType::kBF16, DType::kF16}, {d.depth, prefix, kvw});
  const auto* valid = ri.need("prefix_valid", {DType::kI8}, {prefix});
  const auto* noise = ri.need("noise", {DType::kF32}, {d.horizon, d.action_dim});
  if (pk != nullptr && pv != nullptr && pk->dtype != pv->dtype) {
    std::fprintf(stderr, "%s: prefix_k and prefix_v must have one dtype\n", a.inputs.c_str());
    ri.ok = false;
  }
  float disp[3];
  const bool has_d = ri.displacement(disp);
  if (!ri.ok || !pk || !pv || !valid || !noise) return 1;
  std::vector<std::uint8_t> vm(static_cast<std::size_t>(prefix));
  for (int i = 0; i < prefix; ++i) vm[i] = static_cast<const std::int8_t*>(valid->data)[i] != 0;
  models::Pi05HeadInputs hin;
  hin.prefix.k = pk->data;
  hin.prefix.v = pv->data;
  hin.prefix.type = pk->dtype == DType::kF32    ? models::KvType::kF32
                    : pk->dtype == DType::kBF16 ? models::KvType::kBF16
                                                : models::KvType::kF16;
  hin.prefix.num_tokens = prefix;
  hin.prefix.valid = vm.data();
  hin.prefix.sample_id = 1;  // one observation: the first chunk converts the K/V, repeats reuse them
  hin.noise = static_cast<const float*>(noise->data);
  hin.displacement_m = (has_d && !a.no_spatial) ? disp : nullptr;
  std::vector<float> chunk(static_cast<std::size_t>(d.horizon) * d.action_dim);
  kernels::ThreadPool pool(a.threads);
  for (int r = 0; r < a.repeat; ++r) {
    const double t1 = now_s();
    if (const Status st = head->run(hin, chunk.data(), &pool); !st.is_ok()) {
      std::fprintf(stderr, "%s\n", st.message());
      return 1;
    }
    std::fprintf(stderr, "chunk %d: %.1f ms%s\n", r, 1e3 * (now_s() - t1),
                 r == 0 ? " (prefix K/V converted)" : " (prefix cached)");
  }
  const std::vector<models::TensorToWrite> outs = {
      {"action_chunk", DType::kF32, {d.horizon, d.action_dim}, chunk.data()}};
  err = models::write_safetensors(a.out, outs, {});
  if (!err.empty()) {
    std::fprintf(stderr, "%s\n", err.c_str());
    return 1;
  }
  std::printf("%s: chunk [%d, %d], %s, %s\n", a.out.c_str(), d.horizon, d.action_dim, a.int8 ? "int8" : "fp32",
              kernels::isa_name(isa.isa));
  return 0;
}

}  // namespace pointact::tools
