// The π0.5 action expert (openpi's Gemma expert) with the paper's spatial injection: the action tokens
// attend to the backbone's per-layer prefix K/V (computed remotely, taken as input) and to each other;
// every RMSNorm is an adaRMS regressed from cond = time conditioning + MLP(d). fp32 or int8 over the
// kernels the GR00T head uses; one arena sized at load, run() allocates nothing. Semantics: models/README.md.
#pragma once

#include <cstdint>
#include <memory>
#include <string>

#include "pointact/core/status.h"
#include "pointact/kernels/isa.h"
#include "pointact/kernels/thread_pool.h"
#include "pointact/models/device_model.h"
#include "pointact/models/head_types.h"

namespace pointact::models {

struct TensorRecorder;

/// The expert's dimensions and the prefix capacity chosen at load.
struct Pi05HeadDims : Pi05Dims {
  int max_prefix_tokens = 0;
};

/// Element type of the prefix K/V the backbone sends (its KV cache's dtype: bf16 in openpi's PyTorch).
enum class KvType : std::uint8_t { kF32, kBF16, kF16 };

/// The backbone's KV cache for one observation: per expert layer l, K and V of every prefix token, after
/// RoPE (as the cache holds them), token-major: element [l][token][kv_head · head_dim + c].
struct Pi05Prefix {
  const void* k = nullptr;
  const void* v = nullptr;
  KvType type = KvType::kF32;
  int num_tokens = 0;                   ///< prefix rows, padding included
  const std::uint8_t* valid = nullptr;  ///< [num_tokens], 1 = real token (attended; counts for positions); nullptr: all
  /// Identifies the observation: the K/V are converted into the head's cache only when it changes (or is 0).
  std::uint64_t sample_id = 0;
};

struct Pi05HeadInputs {
  Pi05Prefix prefix;
  const float* noise = nullptr;           ///< [horizon][action_dim], the flow's start (t = 1)
  const float* displacement_m = nullptr;  ///< d = p_t − p_g [3] in the base frame; nullptr = no spatial term
};

class Pi05Head {
 public:
  /// From an opened device model whose architecture is π0.5, packed for `isa`, with room for
  /// `max_prefix_tokens` prefix rows and `threads` threads.
  static Status load(const DeviceModel& model, kernels::Isa isa, int max_prefix_tokens, int threads,
                     Precision precision, std::unique_ptr<Pi05Head>* out);
  /// From a path: a π0.5 PyTorch checkpoint folder (openpi's conversion or LeRobot's pi05: safetensors +
  /// config.json), or a π0.5 device model file. `spatial_mlp_path`: the spatial MLP from that file.
  static Status load(const std::string& path, kernels::Isa isa, int max_prefix_tokens, int threads, Precision precision,
                     std::unique_ptr<Pi05Head>* out, const std::string& spatial_mlp_path = "");
  /// Loads a checkpoint for the converter: every tensor as the device model stores it goes to `recorder`.
  static Status load_for_conversion(const std::string& checkpoint_dir, Precision precision,
                                    const std::string& spatial_mlp_path, TensorRecorder* recorder,
                                    std::unique_ptr<Pi05Head>* out);
  /// True when `path` is a π0.5 checkpoint folder (its expert's first layer is there, under either
  /// layout's names) or a device model whose architecture is π0.5.
  static bool is_pi05(const std::string& path);

  /// One action chunk, normalised, [horizon][action_dim]. An error on a prefix outside the capacity or
  /// without a valid token; non-finite inputs are the caller's to reject. Allocates nothing.
  Status run(const Pi05HeadInputs& in, float* chunk, kernels::ThreadPool* pool);
  /// The work run() does for a prefix of `prefix_tokens` rows of which `valid_tokens` are attended (−1:
  /// all); prefix_cached: the observation is the one already in the cache.
  HeadCost cost(int prefix_tokens, bool prefix_cached, int valid_tokens = -1) const;

  const Pi05HeadDims& dims() const { return dims_; }
  /// Where z_spatial joins ("adarms_cond" or "time_mlp_input"), as the model's metadata says.
  const std::string& injection() const;
  std::int64_t parameters() const;  ///< the expert's parameters: layers, final norm, projections, time MLP
  std::size_t weight_bytes() const;
  std::size_t activation_bytes() const;
  ~Pi05Head();

  struct Impl;

 private:
  Pi05Head() = default;
  Pi05HeadDims dims_;
  std::unique_ptr<Impl> impl_;
};

}  // namespace pointact::models
