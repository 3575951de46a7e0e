// π0.5's backbone input as its action expert consumes it: every layer's prefix K/V of one observation,
// assembled on the DDS ingest thread from the per-layer samples (each checked against the model: layer
// count, KV width, token capacity, dtype, finite values; one observation's layers only) and handed to
// the control thread whole through the triple buffer. The values stay in their 16-bit wire dtype; the
// expert converts them once per observation.
#pragma once

#include <cstddef>
#include <cstdint>
#include <vector>

namespace pointact::pipeline {

/// Layers one observation can have (the wire's PrefixKv MAX_LAYERS; the assembly keeps one bit per layer).
inline constexpr int kMaxPrefixLayers = 64;

/// One layer's sample as received (a view: the pointers stay owned by the caller's sample).
struct PrefixKvLayerView {
  std::int64_t stamp_ns = 0;
  std::uint64_t episode_id = 0, observation_id = 0;
  std::uint32_t layer = 0, num_layers = 0, num_tokens = 0, kv_width = 0;
  std::uint8_t dtype = 0;               ///< raw PrefixKvDtype value as received
  const std::uint8_t* valid = nullptr;  ///< [valid_capacity]
  std::size_t valid_capacity = 0;
  const std::uint8_t* data = nullptr;  ///< [data_capacity] bytes: K then V
  std::uint32_t data_length = 0;
  std::size_t data_capacity = 0;
};

/// The expert's view of its input: what a frame must match.
struct PrefixKvShape {
  int num_layers = 0, kv_width = 0, max_tokens = 0;
};

struct PrefixKvFrame {
  bool valid = false;
  char problem[160] = {};  ///< why !valid
  std::int64_t stamp_ns = 0;
  std::uint64_t episode_id = 0;
  std::uint64_t sample_id = 0;  ///< increases per assembled observation (the expert's cache key)
  int num_tokens = 0;
  bool bf16 = true;                       ///< else IEEE half
  std::vector<std::uint8_t> token_valid;  ///< [max_tokens]
  /// [layers][num_tokens][kv_width] each, sized once for max_tokens.
  std::vector<std::uint16_t> k, v;
};

/// Which layers of which observation the frame being assembled holds.
struct PrefixKvAssembly {
  bool started = false;  ///< an observation is being assembled (or was refused: see failed)
  std::uint64_t observation_id = 0;
  std::uint64_t layers_seen = 0;  ///< bit l: layer l arrived
  bool failed = false;            ///< a layer was refused: the frame is published invalid once, then ignored
};

/// Sizes `frame` for `shape` (start-up only: allocates). shape.num_layers must be 1..kMaxPrefixLayers.
void reserve_prefix_frame(const PrefixKvShape& shape, PrefixKvFrame* frame);
/// Adds one layer to the observation being assembled in `frame` (a new observation id restarts it). True
/// when the frame is ready to publish: every layer arrived (valid), or a layer was refused (invalid, with
/// the problem). Never allocates.
bool add_prefix_layer(const PrefixKvLayerView& msg, const PrefixKvShape& shape, std::uint64_t sample_id,
                      PrefixKvAssembly* assembly, PrefixKvFrame* frame);

}  // namespace pointact::pipeline
