#include "pointact/pipeline/prefix_kv.h"

#include <cstdarg>
#include <cstdio>
#include <cstring>

#include "pointact/core/clock.h"
#include "pointact/pipeline/tick_types.h"

namespace pointact::pipeline {

namespace {

constexpr std::uint8_t kDtypeBf16 = 1, kDtypeF16 = 2;  // PrefixKv DTYPE_* (runtime/msgs checks the values)

// All exponent bits set: infinity or NaN, in bf16 (8-bit exponent) or IEEE half (5-bit).
bool finite16(const std::uint16_t* x, std::size_t n, bool bf16, std::size_t* bad) {
  const std::uint16_t mask = bf16 ? 0x7F80 : 0x7C00;
  for (std::size_t i = 0; i < n; ++i) {
    if ((x[i] & mask) == mask) {
      *bad = i;
      return false;
    }
  }
  return true;
}

// Publishes the observation as refused, with why; its other layers are then ignored.
__attribute__((format(printf, 4, 5))) bool refuse(PrefixKvFrame* f, PrefixKvAssembly* a, std::uint64_t sample_id,
                                                  const char* fmt, ...) {
  va_list ap;
  va_start(ap, fmt);
  std::vsnprintf(f->problem, sizeof f->problem, fmt, ap);
  va_end(ap);
  f->valid = false;
  f->sample_id = sample_id;
  a->failed = true;
  return true;
}

}  // namespace

void reserve_prefix_frame(const PrefixKvShape& s, PrefixKvFrame* f) {
  const std::size_t n = static_cast<std::size_t>(s.num_layers) * s.max_tokens * s.kv_width;
  f->k.assign(n, 0);
  f->v.assign(n, 0);
  f->token_valid.assign(static_cast<std::size_t>(s.max_tokens), 0);
}

bool add_prefix_layer(const PrefixKvLayerView& m, const PrefixKvShape& s, std::uint64_t sample_id, PrefixKvAssembly* a,
                      PrefixKvFrame* f) {
  if (!a->started || m.observation_id != a->observation_id) {
    // A new observation: whatever was half-assembled is dropped (its remaining layers were superseded).
    a->started = true;
    a->observation_id = m.observation_id;
    a->layers_seen = 0;
    a->failed = false;
    f->valid = false;
    f->problem[0] = '\0';
    f->stamp_ns = m.stamp_ns;
    f->episode_id = m.episode_id;
    f->num_tokens = static_cast<int>(m.num_tokens);
    f->bf16 = m.dtype == kDtypeBf16;
  }
  if (a->failed) return false;
  if (!core::plausible_stamp(m.stamp_ns)) {
    f->stamp_ns = 0;  // ages are never computed from it
    return refuse(f, a, sample_id, "prefix_kv stamp %lld ns is not a time", static_cast<long long>(m.stamp_ns));
  }
  if (s.num_layers < 1 || s.num_layers > kMaxPrefixLayers || m.num_layers != static_cast<std::uint32_t>(s.num_layers) ||
      m.layer >= m.num_layers) {
    return refuse(f, a, sample_id, "prefix_kv layer %u of %u: the model's expert has %d layers", m.layer, m.num_layers,
                  s.num_layers);
  }
  if (static_cast<int>(m.kv_width) != s.kv_width) {
    return refuse(f, a, sample_id, "prefix_kv kv_width %u, the model's expert attends with %d (kv_heads x head_dim)",
                  m.kv_width, s.kv_width);
  }
  const int cap = static_cast<int>(m.valid_capacity) < s.max_tokens ? static_cast<int>(m.valid_capacity) : s.max_tokens;
  if (m.num_tokens == 0 || cap < 1 || m.num_tokens > static_cast<std::uint32_t>(cap)) {
    return refuse(f, a, sample_id, "prefix_kv has %u tokens, expected 1..%d (pointactd's prefix capacity)",
                  m.num_tokens, cap);
  }
  if (m.dtype != kDtypeBf16 && m.dtype != kDtypeF16) {
    return refuse(f, a, sample_id, "prefix_kv dtype %u is not bf16 (1) or f16 (2)", m.dtype);
  }
  if (static_cast<int>(m.num_tokens) != f->num_tokens || (m.dtype == kDtypeBf16) != f->bf16 ||
      m.stamp_ns != f->stamp_ns || m.episode_id != f->episode_id) {
    return refuse(f, a, sample_id,
                  "prefix_kv layer %u of observation %llu disagrees with its first layer (tokens, dtype, stamp or "
                  "episode)",
                  m.layer, static_cast<unsigned long long>(m.observation_id));
  }
  const std::size_t n = static_cast<std::size_t>(m.num_tokens) * m.kv_width;
  if (2 * n * 2 > m.data_capacity || m.data_length != 2 * n * 2) {
    return refuse(f, a, sample_id,
                  "prefix_kv data_length %u, expected %zu (K and V of %u tokens x %u x 2 B) within %zu", m.data_length,
                  2 * n * 2, m.num_tokens, m.kv_width, m.data_capacity);
  }
  for (std::uint32_t t = 0; t < m.num_tokens; ++t) {
    if (m.valid[t] > 1) return refuse(f, a, sample_id, "prefix_kv valid[%u] = %u: must be 0 or 1", t, m.valid[t]);
  }
  if (a->layers_seen != 0 && std::memcmp(m.valid, f->token_valid.data(), m.num_tokens) != 0) {
    return refuse(f, a, sample_id, "prefix_kv layer %u's validity mask differs from its first layer's", m.layer);
  }
  if ((a->layers_seen >> m.layer & 1u) != 0) return false;  // a duplicate (retransmission): already have it
  std::uint16_t* k = f->k.data() + static_cast<std::size_t>(m.layer) * n;
  std::uint16_t* v = f->v.data() + static_cast<std::size_t>(m.layer) * n;
  std::memcpy(k, m.data, n * 2);
  std::memcpy(v, m.data + n * 2, n * 2);
  std::size_t bad = 0;
  if (!finite16(k, n, f->bf16, &bad) || !finite16(v, n, f->bf16, &bad)) {
    return refuse(f, a, sample_id, "prefix_kv layer %u: token %zu element %zu is not finite", m.layer, bad / m.kv_width,
                  bad % m.kv_width);
  }
  if (a->layers_seen == 0) {
    int attended = 0;
    for (std::uint32_t t = 0; t < m.num_tokens; ++t) attended += m.valid[t];
    if (attended == 0) return refuse(f, a, sample_id, "prefix_kv valid is all zero: no prefix token to attend to");
    std::memcpy(f->token_valid.data(), m.valid, m.num_tokens);
  }
  a->layers_seen |= std::uint64_t{1} << m.layer;
  const std::uint64_t all = s.num_layers >= 64 ? ~std::uint64_t{0} : (std::uint64_t{1} << s.num_layers) - 1;
  if (a->layers_seen != all) return false;
  f->valid = true;
  f->sample_id = sample_id;
  return true;
}

}  // namespace pointact::pipeline
