// Runs one action chunk of a GR00T-layout checkpoint on an inputs file (tensor names as in
// reference_head.py) and writes `action_chunk` [H, A] F32, for the parity test against the NumPy reference.
//   run_head_chunk CHECKPOINT_DIR EMBODIMENT INPUTS.safetensors OUT.safetensors [--no-spatial] [--int8]
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <string>
#include <vector>

#include "pointact/kernels/isa.h"
#include "pointact/models/gr00t_head.h"
#include "pointact/models/safetensors.h"

using namespace pointact;

int main(int argc, char** argv) {
  if (argc < 5) {
    std::fprintf(stderr, "usage: run_head_chunk CHECKPOINT_DIR EMBODIMENT INPUTS OUT [--no-spatial] [--int8]\n");
    return 2;
  }
  bool no_spatial = false, int8 = false;
  for (int i = 5; i < argc; ++i) {
    if (std::strcmp(argv[i], "--no-spatial") == 0) {
      no_spatial = true;
    } else if (std::strcmp(argv[i], "--int8") == 0) {
      int8 = true;
    } else {
      std::fprintf(stderr, "run_head_chunk: unknown option '%s'\n", argv[i]);
      return 2;
    }
  }
  std::string err;
  auto in = models::SafetensorsFile::open(argv[3], &err);
  if (!in) {
    std::fprintf(stderr, "%s\n", err.c_str());
    return 1;
  }
  auto need = [&](const char* name) -> const models::TensorView* {
    const models::TensorView* t = in->find(name);
    if (t == nullptr) std::fprintf(stderr, "%s: no tensor '%s'\n", argv[3], name);
    return t;
  };
  const auto* state = need("state");
  const auto* vl = need("vl_features");
  const auto* img = need("image_mask");
  const auto* att = need("attention_mask");
  const auto* noise = need("noise");
  if (!state || !vl || !img || !att || !noise) return 1;
  float d[3];
  const float* disp = nullptr;
  if (const auto* dv = in->find("displacement")) {
    std::memcpy(d, dv->data, sizeof d);
    disp = d;
  } else if (in->find("target_point") && in->find("gripper_point")) {
    const auto* pt = static_cast<const float*>(in->find("target_point")->data);
    const auto* pg = static_cast<const float*>(in->find("gripper_point")->data);
    for (int i = 0; i < 3; ++i) d[i] = pt[i] - pg[i];
    disp = d;
  }
  const int num_vl = static_cast<int>(vl->shape[0]);
  const kernels::IsaChoice isa = kernels::choose_isa_from_env();
  if (isa.error) {
    std::fprintf(stderr, "%s\n", isa.error);
    return 2;
  }
  auto head = models::Gr00tHead::load(argv[1], std::atoi(argv[2]), isa.isa, num_vl, 2, &err,
                                      int8 ? models::Precision::kInt8 : models::Precision::kFp32);
  if (!head) {
    std::fprintf(stderr, "%s\n", err.c_str());
    return 1;
  }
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
  hin.displacement_m = no_spatial ? nullptr : disp;
  const auto& dims = head->dims();
  std::vector<float> chunk(static_cast<std::size_t>(dims.horizon) * dims.action_dim);
  kernels::ThreadPool pool(2);
  if (!head->run(hin, chunk.data(), &pool, &err)) {
    std::fprintf(stderr, "%s\n", err.c_str());
    return 1;
  }
  err = models::write_safetensors(argv[4], {{"action_chunk", models::DType::kF32, {dims.horizon, dims.action_dim},
                                             chunk.data()}}, {});
  if (!err.empty()) {
    std::fprintf(stderr, "%s\n", err.c_str());
    return 1;
  }
  std::printf("%s: chunk [%d, %d] on %s, %s, %d blocks, %d VL tokens\n", argv[4], dims.horizon, dims.action_dim,
              kernels::isa_name(isa.isa), int8 ? "int8" : "fp32", dims.layers, num_vl);
  return 0;
}
