// The GR00T N1.6 flow-matching action head with the paper's spatial injection: cond = temb + MLP(d) feeds
// every AdaLN consumer (all DiT blocks and the final layer). fp32 path over the kernels; weights are
// sliced to one embodiment and packed at load, all buffers are sized at load, run() allocates nothing.
// Spec: shared/docs/gr00t-n1.6-action-head.md; method: shared/docs/method.md.
#pragma once

#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "pointact/core/status.h"
#include "pointact/kernels/isa.h"
#include "pointact/kernels/sgemm.h"
#include "pointact/kernels/thread_pool.h"
#include "pointact/models/device_model.h"
#include "pointact/models/head_types.h"
#include "pointact/models/safetensors.h"

namespace pointact::models {

/// The head's dimensions (as its device model records them) and the VL token capacity chosen at load.
struct Gr00tHeadDims : HeadDims {
  int max_vl_tokens = 0;
};

struct HeadSource;
struct TensorRecorder;

struct Gr00tHeadInputs {
  const float* state = nullptr;  ///< [state_dim], normalised, zero-padded
  const float* vl = nullptr;     ///< [num_vl][vl_width], raw backbone features
  int num_vl = 0;
  const std::uint8_t* image_mask = nullptr;      ///< [num_vl], 1 = image token
  const std::uint8_t* attention_mask = nullptr;  ///< [num_vl], 1 = real token (0 = padding)
  const float* noise = nullptr;                  ///< [horizon][action_dim], the flow's start
  const float* displacement_m = nullptr;         ///< d = p_t − p_g [3] in the base frame; nullptr = no spatial term
  /// Identifies the VL sample (backbone output): vlln and the cross-attention K/V are recomputed only when
  /// it changes (or is 0), or num_vl or a mask does, since the backbone runs at ~10 Hz and the head every
  /// tick.
  std::uint64_t vl_sample_id = 0;
};

using Gr00tHeadCost = HeadCost;

/// Kinds of work in one run(), for a profile of where the time goes (pointact-bench head --profile).
enum class HeadPart : int {
  kAdaLn,        ///< the AdaLN regressions (every block's and the final layer's), all Euler steps in one pass
  kAttnLinears,  ///< q, o and the self-attention k, v projections
  kCrossKv,      ///< the cross-attention K/V over the VL tokens (a new VL sample only)
  kFfn,          ///< the two feed-forward linears of every block
  kCodec,        ///< state encoder, action encoder, final projection, action decoder
  kSpatial,      ///< the spatial MLP
  kAttention,    ///< the attention itself (scores, softmax, weighted values)
  kElementwise,  ///< norms, modulation, residual adds, copies
  kCount
};
const char* head_part_name(HeadPart part);

/// Time, calls and the work counted the way cost() counts it, per kind, summed over profiled runs: per
/// run, the parts' work adds up to cost()'s field by field, so each part has a floor of its own.
struct Gr00tHeadProfile {
  struct Part {
    double ns = 0;
    HeadCost work;
    long long calls = 0;
  };
  Part parts[static_cast<int>(HeadPart::kCount)];
  double total_ns = 0;  ///< whole run() calls
  int runs = 0;
};
/// Every part's work together: runs × cost() of the profiled call.
HeadCost profile_work(const Gr00tHeadProfile& profile);

class Gr00tHead {
 public:
  /// Builds the head from an opened device model (pointactd's path: the file is opened once), packed for
  /// `isa`, with buffers for up to `max_vl_tokens` VL tokens and `threads` threads. Every tensor's
  /// presence, dtype and shape is checked; errors name the tensor, expected and found.
  static Status load(const DeviceModel& model, kernels::Isa isa, int max_vl_tokens, int threads, Precision precision,
                     std::unique_ptr<Gr00tHead>* out);
  /// The same from a path: a GR00T N1.6 checkpoint folder (safetensors + config.json), sliced to
  /// `embodiment`, or a device model file (its embodiment; pass −1 or that id). For tools and tests.
  static std::unique_ptr<Gr00tHead> load(const std::string& path, int embodiment, kernels::Isa isa, int max_vl_tokens,
                                         int threads, std::string* error, Precision precision = Precision::kFp32);
  /// Loads a checkpoint for the converter: every tensor, as the device model will store it (sliced,
  /// transposed, quantised for kInt8), goes to `recorder`; the spatial MLP from `spatial_mlp_path` if set.
  static Status load_for_conversion(const std::string& checkpoint_dir, int embodiment, Precision precision,
                                    const std::string& spatial_mlp_path, TensorRecorder* recorder,
                                    std::unique_ptr<Gr00tHead>* out);

  /// One action chunk, normalised, [horizon][action_dim]. An error on inputs outside the capacity;
  /// non-finite inputs are the caller's to reject. Allocates nothing, on success or failure.
  Status run(const Gr00tHeadInputs& in, float* chunk, kernels::ThreadPool* pool);
  /// run(), timing every op into `profile` (added to what it holds). Two clock reads per op (about
  /// 1,300 per chunk at full size): for benchmarks, not the control loop.
  Status run_profiled(const Gr00tHeadInputs& in, float* chunk, kernels::ThreadPool* pool, Gr00tHeadProfile* profile);

  const Gr00tHeadDims& dims() const { return dims_; }
  /// The work run() does for `num_vl` tokens, with a displacement (the spatial MLP runs); vl_cached: the
  /// VL sample is the one already cached. A cross block's attention and its K/V rows only cover its own
  /// keys: text_keys / image_keys are the attended text and image tokens (−1: all num_vl for every block,
  /// more than any real call does).
  Gr00tHeadCost cost(int num_vl, bool vl_cached, int text_keys = -1, int image_keys = -1) const;
  /// The spatial MLP alone: z = fc2(relu(fc1(d))) into z[hidden], as run() computes it. Returns the
  /// number of floats written (0 without a spatial MLP). Uses the head's buffers: not concurrent with run().
  std::size_t spatial_embedding(const float* displacement_m, float* z, kernels::ThreadPool* pool);
  /// Parameters of the DiT (timestep encoder + blocks + final layer), as gr00t-n1.6-action-head.md §4 counts.
  std::int64_t dit_parameters() const;
  /// Bytes of packed weights and of activation buffers held by this head.
  std::size_t weight_bytes() const;
  std::size_t activation_bytes() const;
  ~Gr00tHead();

  struct Impl;
  struct LoadContext;

 private:
  static Status load_impl(const HeadSource& source, kernels::Isa isa, int max_vl_tokens, int threads,
                          Precision precision, LoadContext* ctx, std::unique_ptr<Gr00tHead>* out);
  Gr00tHead() = default;
  Gr00tHeadDims dims_;
  std::unique_ptr<Impl> impl_;
};

}  // namespace pointact::models
