// pointact-convert: convert a GR00T N1.6 or π0.5 checkpoint into a device model, inspect it, and run its
// action head on recorded inputs, so a user can prove the runtime matches their PyTorch policy. The π0.5
// commands are in pi05_commands.cpp; the checkpoint's architecture picks them.

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <string>
#include <vector>

#include "convert_args.h"
#include "pointact/convert/convert_checkpoint.h"
#include "pointact/core/cli.h"
#include "pointact/kernels/isa.h"
#include "pointact/models/gr00t_head.h"
#include "pointact/models/pi05_head.h"
#include "pointact/models/safetensors.h"
#include "run_inputs.h"

namespace {

using namespace pointact;

void usage(std::FILE* out) {
  std::fprintf(
      out,
      "Usage:\n"
      "  pointact-convert convert --checkpoint DIR --embodiment TAG|ID --out MODEL.safetensors\n"
      "                           [--precision int8|fp32] [--spatial-mlp FILE.safetensors]\n"
      "                           [--norm-stats FILE] [--injection adarms_cond|time_mlp_input]   (pi0.5)\n"
      "      writes the device model: one embodiment, its statistics, quantised linears, a report\n"
      "  pointact-convert inspect --checkpoint DIR|MODEL [--embodiment ID] [--vl-tokens N] [--precision fp32|int8]\n"
      "      dimensions, DiT parameter count, packed weight and activation bytes of the head\n"
      "  pointact-convert run --checkpoint DIR|MODEL [--embodiment ID] --inputs IN.safetensors --out OUT.safetensors\n"
      "                       [--precision fp32|int8] [--threads N] [--no-spatial] [--repeat N] [--unnormalise]\n"
      "      one action chunk (normalised) written as 'action_chunk' [horizon, action_dim] F32; with\n"
      "      --unnormalise (device models: they carry the statistics) also 'action_chunk_unnormalised'\n"
      "      [horizon, D]: each action key min-max inverted, (clip(x, -1, 1) + 1) / 2 * (max - min) + min\n"
      "\n"
      "--checkpoint takes a GR00T N1.6 checkpoint folder (then --embodiment is required), a pi0.5\n"
      "checkpoint folder (openpi's PyTorch conversion or LeRobot's pi05; --embodiment optional, a name) or a\n"
      "device model file (--model is the same option).\n"
      "GR00T IN tensors: state [S] F32, vl_features [L, VL] F32, image_mask [L] I8, attention_mask [L] I8,\n"
      "noise [H, A] F32, and displacement [3] F32 or target_point + gripper_point [3] F32 (metres, base frame).\n"
      "pi0.5 IN tensors: prefix_k, prefix_v [layers, P, kv_heads * head_dim] F32/BF16/F16 (the backbone's\n"
      "post-RoPE KV cache), prefix_valid [P] I8, noise [H, A] F32, displacement as above. pi0.5 statistics:\n"
      "openpi's norm_stats.json (q01 / q99), default <checkpoint>/norm_stats.json; --injection: where the\n"
      "checkpoint adds MLP(d) (default adarms_cond, after the time MLP). inspect: --prefix-tokens N (816).\n"
      "POINTACT_MAX_ISA caps the kernels' instruction set. Exit: 0 ok, 1 failure, 2 usage.\n");
}

using Args = tools::ConvertArgs;

bool parse(int argc, char** argv, Args* a) {
  if (argc < 2) return false;
  a->cmd = argv[1];
  for (int i = 2; i < argc; ++i) {
    const std::string k = argv[i];
    auto val = [&]() -> const char* {
      if (i + 1 >= argc) {
        std::fprintf(stderr, "pointact-convert: %s needs a value\n", k.c_str());
        std::exit(2);
      }
      return argv[++i];
    };
    if (k == "--checkpoint" || k == "--model") {
      a->checkpoint = val();
    } else if (k == "--spatial-mlp") {
      a->spatial_mlp = val();
    } else if (k == "--inputs") {
      a->inputs = val();
    } else if (k == "--out") {
      a->out = val();
    } else if (k == "--embodiment") {
      a->embodiment_arg = val();
      char* end = nullptr;
      const long v = std::strtol(a->embodiment_arg.c_str(), &end, 10);
      a->embodiment = (*end == '\0' && !a->embodiment_arg.empty()) ? static_cast<int>(v) : -2;  // -2: a tag
    } else if (k == "--norm-stats") {
      a->norm_stats = val();
    } else if (k == "--injection") {
      a->injection = val();
    } else if (k == "--prefix-tokens") {
      a->prefix_tokens = static_cast<int>(core::int_arg("pointact-convert", "--prefix-tokens", val(), 1, 4096));
    } else if (k == "--vl-tokens") {
      a->vl_tokens = static_cast<int>(core::int_arg("pointact-convert", "--vl-tokens", val(), 1, 4096));
    } else if (k == "--threads") {
      a->threads = static_cast<int>(core::int_arg("pointact-convert", "--threads", val(), 1, 256));
    } else if (k == "--repeat") {
      a->repeat = static_cast<int>(core::int_arg("pointact-convert", "--repeat", val(), 1, 1000000));
    } else if (k == "--no-spatial") {
      a->no_spatial = true;
    } else if (k == "--unnormalise") {
      a->unnormalise = true;
    } else if (k == "--precision") {
      const std::string p = val();
      if (p != "fp32" && p != "int8") {
        std::fprintf(stderr, "pointact-convert: --precision is fp32 or int8, not '%s'\n", p.c_str());
        std::exit(2);
      }
      a->int8 = p == "int8";
    } else if (k == "--help" || k == "-h") {
      usage(stdout);
      std::exit(0);
    } else {
      std::fprintf(stderr, "pointact-convert: unknown option '%s' (see --help)\n", k.c_str());
      std::exit(2);
    }
  }
  return !a->checkpoint.empty();
}

double now_s() { return std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch()).count(); }

}  // namespace

int main(int argc, char** argv) {
  if (argc >= 2 && (std::strcmp(argv[1], "--help") == 0 || std::strcmp(argv[1], "-h") == 0)) {
    usage(stdout);
    return 0;
  }
  Args a;
  if (!parse(argc, argv, &a) || (a.cmd != "inspect" && a.cmd != "run" && a.cmd != "convert")) {
    usage(stderr);
    return 2;
  }
  if (models::Pi05Head::is_pi05(a.checkpoint)) return tools::pi05_main(a);
  if (a.cmd == "convert") {
    if (a.out.empty() || a.embodiment_arg.empty()) {
      std::fprintf(stderr, "pointact-convert convert: --embodiment and --out are required\n");
      return 2;
    }
    std::string report;
    std::fprintf(stderr, "converting %s (embodiment %s, %s) ...\n", a.checkpoint.c_str(), a.embodiment_arg.c_str(),
                 a.int8 ? "int8" : "fp32");
    const double c0 = now_s();
    convert::ConvertOptions co;
    co.checkpoint_dir = a.checkpoint;
    co.embodiment = a.embodiment_arg;
    co.precision = a.int8 ? models::Precision::kInt8 : models::Precision::kFp32;
    co.spatial_mlp_path = a.spatial_mlp;
    co.out_path = a.out;
    if (const Status st = convert::convert_checkpoint(co, &report); !st.is_ok()) {
      std::fprintf(stderr, "%s\n", st.message());
      return 1;
    }
    std::printf("%s", report.c_str());
    std::printf("wrote %s in %.1f s\n", a.out.c_str(), now_s() - c0);
    return 0;
  }
  if (a.embodiment == -2) {
    std::fprintf(stderr, "pointact-convert %s: --embodiment takes a number here (tags are for convert)\n",
                 a.cmd.c_str());
    return 2;
  }
  const kernels::IsaChoice isa = kernels::choose_isa_from_env();
  if (isa.error != nullptr) {
    std::fprintf(stderr, "pointact-convert: %s\n", isa.error);
    return 2;
  }
  std::string err;
  std::unique_ptr<models::SafetensorsFile> in;
  int num_vl = a.vl_tokens;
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
    if (const auto* vl = in->find("vl_features"); vl != nullptr && vl->shape.size() == 2) {
      num_vl = static_cast<int>(vl->shape[0]);
    }
  }
  std::fprintf(stderr, "loading %s (embodiment %d, %s, %s) ...\n", a.checkpoint.c_str(), a.embodiment,
               a.int8 ? "int8" : "fp32", kernels::isa_name(isa.isa));
  const double t0 = now_s();
  auto head = models::Gr00tHead::load(a.checkpoint, a.embodiment, isa.isa, num_vl, a.threads, &err,
                                      a.int8 ? models::Precision::kInt8 : models::Precision::kFp32);
  if (!head) {
    std::fprintf(stderr, "%s\n", err.c_str());
    return 1;
  }
  const auto& d = head->dims();
  std::fprintf(stderr, "loaded in %.1f s\n", now_s() - t0);
  if (a.cmd == "inspect") {
    std::printf("GR00T N1.6 head: %d blocks, %d wide (%d heads x %d), FFN %d, VL width %d, output %d\n", d.layers,
                d.hidden, d.heads, d.head_dim, d.ffn, d.vl_width, d.out_dim);
    std::printf("state %d, action %d, horizon %d (T = %d tokens), %d Euler steps, spatial MLP %s\n", d.state_dim,
                d.action_dim, d.horizon, d.horizon + 1, d.num_steps,
                d.spatial_hidden > 0 ? ("hidden " + std::to_string(d.spatial_hidden)).c_str() : "absent");
    std::printf("DiT parameters: %lld (%.3f B)\n", static_cast<long long>(head->dit_parameters()),
                head->dit_parameters() / 1e9);
    std::printf("packed weights: %.1f MB (%s), activations for %d VL tokens, %d threads: %.2f MB\n",
                head->weight_bytes() / 1e6, a.int8 ? "int8" : "fp32", num_vl, a.threads,
                head->activation_bytes() / 1e6);
    return 0;
  }
  // Every input checked against the model before use: a file made for another horizon or width is refused.
  tools::RunInputs ri{in.get(), a.inputs};
  using models::DType;
  const auto* state = ri.need("state", {DType::kF32}, {d.state_dim});
  const auto* vl = ri.need("vl_features", {DType::kF32}, {num_vl, d.vl_width});
  const auto* img = ri.need("image_mask", {DType::kI8}, {num_vl});
  const auto* att = ri.need("attention_mask", {DType::kI8}, {num_vl});
  const auto* noise = ri.need("noise", {DType::kF32}, {d.horizon, d.action_dim});
  float disp[3];
  const bool has_d = ri.displacement(disp);
  if (!ri.ok || !state || !vl || !img || !att || !noise) return 1;
  std::vector<std::uint8_t> im(num_vl), am(num_vl);
  for (int i = 0; i < num_vl; ++i) {
    im[i] = static_cast<const std::int8_t*>(img->data)[i] != 0;
    am[i] = static_cast<const std::int8_t*>(att->data)[i] != 0;
  }
  models::Gr00tHeadInputs hin;
  hin.state = static_cast<const float*>(state->data);
  hin.vl = static_cast<const float*>(vl->data);
  hin.num_vl = num_vl;
  hin.image_mask = im.data();
  hin.attention_mask = am.data();
  hin.noise = static_cast<const float*>(noise->data);
  hin.displacement_m = (has_d && !a.no_spatial) ? disp : nullptr;
  hin.vl_sample_id = 1;  // one VL sample: the first chunk computes the cross-attention K/V, repeats reuse them
  std::vector<float> chunk(static_cast<std::size_t>(d.horizon) * d.action_dim);
  kernels::ThreadPool pool(a.threads);
  for (int r = 0; r < a.repeat; ++r) {
    const double t1 = now_s();
    if (const Status st = head->run(hin, chunk.data(), &pool); !st.is_ok()) {
      std::fprintf(stderr, "%s\n", st.message());
      return 1;
    }
    std::fprintf(stderr, "chunk %d: %.1f ms%s\n", r, 1e3 * (now_s() - t1),
                 r == 0 ? " (cross-attention K/V computed)" : " (K/V cached)");
  }
  std::vector<models::TensorToWrite> outs = {
      {"action_chunk", models::DType::kF32, {d.horizon, d.action_dim}, chunk.data()}};
  std::vector<float> unnorm;
  if (a.unnormalise) {
    // GR00T's min-max inverse per action key, keys in the statistics' order (gr00t-n1.6-action-head.md §3).
    auto model = models::SafetensorsFile::open(a.checkpoint, &err);
    if (!model || model->metadata().count("pointact") == 0) {
      std::fprintf(stderr, "pointact-convert: --unnormalise needs a device model (it carries the statistics)\n");
      return 2;
    }
    models::DeviceModelInfo info;
    const Status parsed = models::parse_device_model_metadata(model->metadata().at("pointact"), a.checkpoint, &info);
    if (!parsed.is_ok()) {
      std::fprintf(stderr, "pointact-convert: %s\n", parsed.message());
      return 1;
    }
    const std::vector<float> lo(info.normalization.action_min.begin(), info.normalization.action_min.end());
    const std::vector<float> hi(info.normalization.action_max.begin(), info.normalization.action_max.end());
    const int D = static_cast<int>(lo.size());
    if (D == 0 || D > d.action_dim) {
      std::fprintf(stderr, "%s: %d action statistics for a %d-wide action\n", a.checkpoint.c_str(), D, d.action_dim);
      return 1;
    }
    unnorm.resize(static_cast<std::size_t>(d.horizon) * D);
    for (int t = 0; t < d.horizon; ++t) {
      for (int c = 0; c < D; ++c) {
        const float x = std::clamp(chunk[static_cast<std::size_t>(t) * d.action_dim + c], -1.0f, 1.0f);
        unnorm[static_cast<std::size_t>(t) * D + c] = (x + 1.0f) / 2.0f * (hi[c] - lo[c]) + lo[c];
      }
    }
    outs.push_back({"action_chunk_unnormalised", models::DType::kF32, {d.horizon, D}, unnorm.data()});
  }
  err = models::write_safetensors(a.out, outs, {});
  if (!err.empty()) {
    std::fprintf(stderr, "%s\n", err.c_str());
    return 1;
  }
  std::printf("%s: chunk [%d, %d], %s, %s\n", a.out.c_str(), d.horizon, d.action_dim, a.int8 ? "int8" : "fp32",
              kernels::isa_name(isa.isa));
  return 0;
}
