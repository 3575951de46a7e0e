// The head's private state, shared by its loader (gr00t_head_load.cpp) and its forward pass
// (gr00t_head.cpp): packed linears per block, the planned activation buffers, the per-step constants.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "arena_plan.h"
#include "linear.h"
#include "pointact/models/gr00t_head.h"
#include "pointact/models/tensor_recorder.h"

namespace pointact::models {

/// Which keys a block's attention visits.
enum class KeyMask : std::uint8_t {
  kAll,    ///< self-attention over the state and action tokens
  kText,   ///< cross-attention to text tokens (¬image ∧ attended)
  kImage,  ///< cross-attention to image tokens (image ∧ attended)
};

struct Gr00tHead::Impl {
  Gr00tHeadDims d;
  std::vector<float> vlln_w, vlln_b, pos_emb;
  Linear state1, state2, act1, act2, act3, t1, t2, proj_out_1, proj_out_2, dec1, dec2, sp1, sp2;
  struct Block {
    Linear ada, q, k, v, o, ff0, ff2;
    bool cross = false;
    KeyMask mask = KeyMask::kAll;  // cross blocks alternate text and image keys
    bool spatial = true;           // this block's AdaLN regresses from temb + z_spatial (else from temb alone)
  };
  std::vector<Block> blocks;
  // Buffers, sized at load.
  // silu(cond) and silu(temb) per Euler step [num_steps][hidden]; mod: every AdaLN regression's output for
  // every step, [blocks + final][num_steps][2 hidden], computed in one pass per chunk (see forward()).
  // vl: the sample's normalised text rows, then its image rows (the rows the cross blocks attend).
  FloatSpan vl, state_feat, silu_cond, mod, x, a, catbuf, h, z, hn, q, kv_k, kv_v, attn, tmp, ff, y, dec_h, vel,
      scratch, proj, spatial_h, zspatial;
  std::vector<FloatSpan> cross_k, cross_v;    // per cross block, its attended keys only: [keys][hidden]
  std::uint8_t* cached_image_mask = nullptr;  // [max_vl]: the cached sample's masks
  std::uint8_t* cached_attention_mask = nullptr;
  void* qws = nullptr;  // W8A8 activation quantisation + int32 scratch
  void* vlq = nullptr;  // W8A8: the VL features quantised once for every cross block's K and V
  WeightStore weights;  // every packed linear's weights
  AlignedBytes arena;
  std::size_t arena_bytes = 0;
  bool final_spatial = true;                 // the final layer's AdaLN takes z_spatial
  int threads = 1;                           // the largest pool run() accepts (scratch is sized for it)
  kernels::Isa isa = kernels::Isa::kScalar;  // what the weights were packed for (and attention runs with)
  FloatSpan silu_temb;
  FloatSpan temb_steps, tau_steps;     // per Euler step, computed at load
  std::uint64_t cached_vl_sample = 0;  // 0: nothing cached
  int cached_num_vl = 0;
  int cached_text_keys = 0, cached_image_keys = 0;
  std::int64_t dit_params = 0;
  std::size_t weight_bytes = 0;
};

/// Inputs of a load beyond the source: the converter's recorder and a separate spatial-MLP file.
struct Gr00tHead::LoadContext {
  TensorRecorder* recorder = nullptr;  ///< converting: every tensor as the device model stores it
  std::string spatial_mlp_path;        ///< spatial MLP tensors from this file instead of the checkpoint
};

/// Per-step constants (only num_steps distinct buckets): the timestep embedding and the action encoder's
/// sinusoid, computed once at load so no tick pays for them. False if a kernel refused its operands.
bool compute_step_constants(Gr00tHead::Impl& m);

}  // namespace pointact::models
