// The π0.5 expert's private state, shared by its loader (pi05_head_load.cpp) and its forward pass
// (pi05_head.cpp): packed linears per layer, the planned buffers (the prefix K/V cache among them) and
// the per-step time conditioning.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "arena_plan.h"
#include "linear.h"
#include "pointact/models/pi05_head.h"

namespace pointact::models {

struct Pi05Head::Impl {
  Pi05HeadDims d;
  std::string injection = "adarms_cond";  // or "time_mlp_input"
  Linear act_in, act_out, time_in, time_out, final_mod, sp1, sp2;
  struct Layer {
    Linear mod_attn, mod_ffn;  // the adaRMS regressions: [3 width] = scale, shift, gate
    Linear q, k, v, o, gate, up, down;
  };
  std::vector<Layer> layers;
  int max_keys = 0;   // prefix capacity + horizon: the keys of each layer's K/V cache
  int kv_width = 0;   // kv_heads × head_dim
  int kt_blocks = 0;  // blocks of 32 keys per KV head in the transposed K cache (attention_kt_blocks(max_keys))
  // Buffers, sized at load. The K/V cache of every layer: kcache transposed in attention_kt's blocked layout
  // (the attention reads it without a per-step transpose), vcache [max_keys][kv_width]; the prefix keys
  // converted from the backbone's cache once per observation, the action keys rewritten every step.
  FloatSpan kcache, vcache, kact;  // kact [horizon][kv_width]: this step's action keys before the scatter
  FloatSpan sinus;                 // [steps][width] the flow time's sinusoid per step (load)
  FloatSpan time_cond;             // [steps][width] swish(time_mlp_out(swish(time_mlp_in(sinus)))) per step (load)
  FloatSpan cond;                  // [steps][width] what every adaRMS regresses from, this call
  FloatSpan mod;                   // [2 depth + 1][steps][3 width]: every regression's output for every step, this call
  FloatSpan x, z, hn, q, attn, tmp, g, u, vel, th, scratch, rope_cos, rope_sin, spatial_h, zspatial;
  std::uint8_t* key_mask = nullptr;  // [max_keys]: prefix validity, then the action tokens (always 1)
  void* qws = nullptr;
  WeightStore weights;  // every packed linear's weights
  AlignedBytes arena;
  std::size_t arena_bytes = 0;
  int threads = 1;
  kernels::Isa isa = kernels::Isa::kScalar;
  std::vector<float> times;         // the flow time of each Euler step: 1, 1 + dt, … (float32, as openpi steps it)
  std::uint64_t cached_sample = 0;  // 0: nothing cached
  int cached_tokens = 0, cached_valid = 0;
  std::int64_t params = 0;
  std::size_t weight_bytes = 0;
};

}  // namespace pointact::models
