// The π0.5 expert's forward pass (openpi's denoise step, models/README.md), walked by RunExec (run()) and
// CostExec (cost()).
#include <algorithm>
#include <cmath>

#include "head_exec.h"
#include "pi05_head_impl.h"
#include "pointact/kernels/attention.h"
#include "pointact/kernels/ops.h"

namespace pointact::models {

using kernels::Activation;

namespace {

struct Pass {
  const Pi05HeadInputs* in = nullptr;  // null when counting
  kernels::ThreadPool* pool = nullptr;
  int prefix_tokens = 0;
  int valid_tokens = 0;    // attended prefix rows (positions of the actions start after them)
  bool new_prefix = true;  // the prefix K/V are converted into the cache this call
  bool spatial = true;     // the spatial MLP runs (a displacement is given)
};

// Half-split RoPE (openpi's _apply_rope, HF's rotate_half): (x1, x2) → (x1 cos − x2 sin, x2 cos + x1 sin)
// per head of `rows` rows of `heads` heads, with the angles of row r in cos_t / sin_t [r][head_dim / 2].
void rope(float* x, int rows, int heads, int head_dim, int ld, const float* cos_t, const float* sin_t) {
  const int half = head_dim / 2;
  for (int r = 0; r < rows; ++r) {
    const float* c = cos_t + static_cast<std::size_t>(r) * half;
    const float* s = sin_t + static_cast<std::size_t>(r) * half;
    for (int h = 0; h < heads; ++h) {
      float* x1 = x + static_cast<std::size_t>(r) * ld + static_cast<std::size_t>(h) * head_dim;
      float* x2 = x1 + half;
      for (int i = 0; i < half; ++i) {
        const float a = x1[i], b = x2[i];
        x1[i] = a * c[i] - b * s[i];
        x2[i] = b * c[i] + a * s[i];
      }
    }
  }
}

void convert_rows(const void* src, KvType type, std::size_t n, float* dst) {
  switch (type) {
    case KvType::kF32:
      std::copy(static_cast<const float*>(src), static_cast<const float*>(src) + n, dst);
      break;
    case KvType::kBF16:
      kernels::bf16_to_f32(static_cast<const std::uint16_t*>(src), dst, n);
      break;
    case KvType::kF16:
      kernels::f16_to_f32(static_cast<const std::uint16_t*>(src), dst, n);
      break;
  }
}

std::size_t kv_type_bytes(KvType type) { return type == KvType::kF32 ? 4 : 2; }

template <class Exec>
void forward(Pi05Head::Impl& m, const Pass& p, Exec& x) {
  const Pi05HeadDims& d = m.d;
  const Pi05HeadInputs* in = p.in;
  kernels::ThreadPool* pool = p.pool;
  const int w = d.width, H = d.horizon, S = d.num_steps, P = p.prefix_tokens, kvw = m.kv_width;
  const int qw = d.heads * d.head_dim, half = d.head_dim / 2;
  const int kt_blocks = m.kt_blocks, hd = d.head_dim;
  const std::size_t layer_k = static_cast<std::size_t>(d.kv_heads) * kt_blocks * 32 * hd;  // one layer's K
  const std::size_t layer_v = static_cast<std::size_t>(m.max_keys) * kvw;                  // one layer's V
  // Element c (of kv_width) of key t in a layer's transposed K.
  auto kt_at = [&](int t, int c) { return kernels::attention_kt_index(hd, kt_blocks, c / hd, t, c % hd); };

  // Once per observation: the backbone's K/V into the cache (fp32; K transposed), the key mask, the actions'
  // RoPE angles.
  if (p.new_prefix) {
    x.compute([&] {
      const std::size_t n = static_cast<std::size_t>(P) * kvw, bytes = kv_type_bytes(in->prefix.type);
      for_rows(pool, d.depth, [&](int l0, int l1) {
        float row[256];
        for (int l = l0; l < l1; ++l) {
          const auto* ksrc = static_cast<const unsigned char*>(in->prefix.k) + static_cast<std::size_t>(l) * n * bytes;
          const auto* vsrc = static_cast<const unsigned char*>(in->prefix.v) + static_cast<std::size_t>(l) * n * bytes;
          convert_rows(vsrc, in->prefix.type, n, m.vcache.data() + l * layer_v);
          float* kt = m.kcache.data() + l * layer_k;
          for (int t = 0; t < P; ++t) {
            for (int c0 = 0; c0 < kvw; c0 += 256) {
              const int c1 = c0 + 256 < kvw ? c0 + 256 : kvw;
              convert_rows(ksrc + (static_cast<std::size_t>(t) * kvw + c0) * bytes, in->prefix.type,
                           static_cast<std::size_t>(c1 - c0), row);
              for (int c = c0; c < c1; ++c) kt[kt_at(t, c)] = row[c - c0];
            }
          }
          // Keys past the actions' are read by the score blocks: keep them finite (zero).
          for (int t = P + H; t < kt_blocks * 32; ++t) {
            for (int c = 0; c < kvw; ++c) kt[kt_at(t, c)] = 0.0f;
          }
        }
      });
      for (int t = 0; t < P; ++t) m.key_mask[t] = in->prefix.valid == nullptr || in->prefix.valid[t] != 0 ? 1 : 0;
      for (int t = P; t < P + H; ++t) m.key_mask[t] = 1;
      // Positions: valid prefix tokens count, so action i sits at valid + i (openpi: sum(prefix_mask) +
      // cumsum(suffix_mask) − 1). Angles pos / 10000^(2i / head_dim), in double, rounded once.
      for (int r = 0; r < H; ++r) {
        for (int i = 0; i < half; ++i) {
          const double inv_freq = std::pow(10000.0, -2.0 * i / d.head_dim);
          const double a = static_cast<double>(p.valid_tokens + r) * inv_freq;
          m.rope_cos[static_cast<std::size_t>(r) * half + i] = static_cast<float>(std::cos(a));
          m.rope_sin[static_cast<std::size_t>(r) * half + i] = static_cast<float>(std::sin(a));
        }
      }
      m.cached_sample = in->prefix.sample_id;
      m.cached_tokens = P;
      m.cached_valid = p.valid_tokens;
    });
  }

  // Once per call: z_spatial, then every step's conditioning and every adaRMS regression for every step
  // (they depend on the step and the call, never on the flow's state: each weight streams once per chunk).
  x.compute([&] { std::fill(m.zspatial.begin(), m.zspatial.end(), 0.0f); });
  if (p.spatial && d.spatial_hidden > 0) {
    x.linear(m.sp1, 1, [&] {
      return apply(m.sp1, in->displacement_m, 1, 3, m.spatial_h.data(), d.spatial_hidden, Activation::kRelu, m.qws,
                   pool);
    });
    x.linear(m.sp2, 1, [&] {
      return apply(m.sp2, m.spatial_h.data(), 1, d.spatial_hidden, m.zspatial.data(), w, Activation::kNone, m.qws,
                   pool);
    });
  }
  const bool before_mlp = m.injection == "time_mlp_input";
  x.compute([&] {
    const float* base = before_mlp ? m.sinus.data() : m.time_cond.data();
    float* dst = before_mlp ? m.th.data() : m.cond.data();
    for (int s = 0; s < S; ++s) {
      for (int c = 0; c < w; ++c) {
        dst[static_cast<std::size_t>(s) * w + c] = base[static_cast<std::size_t>(s) * w + c] + m.zspatial[c];
      }
    }
  });
  if (before_mlp) {
    // The variant that adds MLP(d) to the sinusoid: the time MLP runs per call (M = steps).
    x.linear(m.time_in, S,
             [&] { return apply(m.time_in, m.th.data(), S, w, m.tmp.data(), w, Activation::kSilu, m.qws, pool); });
    x.linear(m.time_out, S,
             [&] { return apply(m.time_out, m.tmp.data(), S, w, m.cond.data(), w, Activation::kSilu, m.qws, pool); });
  }
  const std::size_t mod_stride = static_cast<std::size_t>(S) * 3 * w;  // one regression, every step
  for (std::size_t l = 0; l < m.layers.size(); ++l) {
    const auto& layer = m.layers[l];
    x.linear(layer.mod_attn, S, [&] {
      return apply(layer.mod_attn, m.cond.data(), S, w, m.mod.data() + 2 * l * mod_stride, 3 * w, Activation::kNone,
                   m.qws, pool);
    });
    x.linear(layer.mod_ffn, S, [&] {
      return apply(layer.mod_ffn, m.cond.data(), S, w, m.mod.data() + (2 * l + 1) * mod_stride, 3 * w,
                   Activation::kNone, m.qws, pool);
    });
  }
  float* mod_final = m.mod.data() + 2 * m.layers.size() * mod_stride;
  x.linear(m.final_mod, S,
           [&] { return apply(m.final_mod, m.cond.data(), S, w, mod_final, 3 * w, Activation::kNone, m.qws, pool); });

  x.compute([&] { std::copy(in->noise, in->noise + static_cast<std::size_t>(H) * d.action_dim, m.x.begin()); });
  // adaRMS: hn = rms(z) · (1 + scale) + shift, scale / shift / gate = the regression's three thirds.
  auto ada_rms = [&](const float* mod) {
    for_rows(pool, H, [&](int r0, int r1) {
      float* hn = m.hn.data() + static_cast<std::size_t>(r0) * w;
      kernels::rms_norm(m.z.data() + static_cast<std::size_t>(r0) * w, r1 - r0, w, w, 1e-6f, hn, w, m.isa);
      kernels::adaln_modulate(hn, r1 - r0, w, w, mod, mod + w);
    });
  };
  auto gated_add = [&](const float* gate) {
    for_rows(pool, H, [&](int r0, int r1) {
      kernels::add_gated_inplace(m.z.data() + static_cast<std::size_t>(r0) * w, r1 - r0, w, w,
                                 m.tmp.data() + static_cast<std::size_t>(r0) * w, w, gate);
    });
  };
  const float scale = 1.0f / std::sqrt(static_cast<float>(d.head_dim));
  const int keys = P + H;
  const double attended = p.valid_tokens + H;
  for (int step = 0; step < S; ++step) {
    x.linear(m.act_in, H, [&] {
      return apply(m.act_in, m.x.data(), H, d.action_dim, m.z.data(), w, Activation::kNone, m.qws, pool);
    });
    for (std::size_t l = 0; l < m.layers.size(); ++l) {
      const auto& layer = m.layers[l];
      const float* mod_a = m.mod.data() + 2 * l * mod_stride + static_cast<std::size_t>(step) * 3 * w;
      const float* mod_f = m.mod.data() + (2 * l + 1) * mod_stride + static_cast<std::size_t>(step) * 3 * w;
      float* kt = m.kcache.data() + l * layer_k;
      float* vc = m.vcache.data() + l * layer_v;
      float* k_act = m.kact.data();
      float* v_act = vc + static_cast<std::size_t>(P) * kvw;  // the actions' keys follow the prefix's
      x.compute([&] { ada_rms(mod_a); });
      x.linear(layer.q, H,
               [&] { return apply(layer.q, m.hn.data(), H, w, m.q.data(), qw, Activation::kNone, m.qws, pool); });
      x.linear(layer.k, H,
               [&] { return apply(layer.k, m.hn.data(), H, w, k_act, kvw, Activation::kNone, m.qws, pool); });
      x.linear(layer.v, H,
               [&] { return apply(layer.v, m.hn.data(), H, w, v_act, kvw, Activation::kNone, m.qws, pool); });
      x.compute([&] {
        rope(m.q.data(), H, d.heads, d.head_dim, qw, m.rope_cos.data(), m.rope_sin.data());
        rope(k_act, H, d.kv_heads, d.head_dim, kvw, m.rope_cos.data(), m.rope_sin.data());
        for (int r = 0; r < H; ++r) {  // into the transposed cache, after the prefix's keys
          for (int c = 0; c < kvw; ++c) kt[kt_at(P + r, c)] = k_act[r * kvw + c];
        }
      });
      kernels::AttentionShape shape{H, keys, d.heads, d.head_dim, qw, kvw, kvw, qw, d.kv_heads};
      x.attention(H, attended, [&] {
        return kernels::attention_kt(shape, m.q.data(), kt, kt_blocks, vc, m.key_mask, scale, m.attn.data(),
                                     m.scratch.data(), pool, m.isa);
      });
      x.linear(layer.o, H,
               [&] { return apply(layer.o, m.attn.data(), H, qw, m.tmp.data(), w, Activation::kNone, m.qws, pool); });
      x.compute([&] { gated_add(mod_a + 2 * w); });
      x.compute([&] { ada_rms(mod_f); });
      // GeGLU: down(gelu_tanh(gate(h)) · up(h)).
      x.linear(layer.gate, H, [&] {
        return apply(layer.gate, m.hn.data(), H, w, m.g.data(), d.ffn, Activation::kGeluTanh, m.qws, pool);
      });
      x.linear(layer.up, H,
               [&] { return apply(layer.up, m.hn.data(), H, w, m.u.data(), d.ffn, Activation::kNone, m.qws, pool); });
      x.compute([&] {
        for_rows(pool, H, [&](int r0, int r1) {
          float* g = m.g.data();
          const float* u = m.u.data();
          for (std::size_t i = static_cast<std::size_t>(r0) * d.ffn; i < static_cast<std::size_t>(r1) * d.ffn; ++i)
            g[i] *= u[i];
        });
      });
      x.linear(layer.down, H, [&] {
        return apply(layer.down, m.g.data(), H, d.ffn, m.tmp.data(), w, Activation::kNone, m.qws, pool);
      });
      x.compute([&] { gated_add(mod_f + 2 * w); });
    }
    const float* mod_n = mod_final + static_cast<std::size_t>(step) * 3 * w;
    x.compute([&] { ada_rms(mod_n); });  // the final norm's gate is unused
    x.linear(m.act_out, H, [&] {
      return apply(m.act_out, m.hn.data(), H, w, m.vel.data(), d.action_dim, Activation::kNone, m.qws, pool);
    });
    x.compute([&] {
      // Euler from noise (t = 1) towards the actions (t = 0): x += dt · v, dt = −1 / steps.
      const float dt = -1.0f / static_cast<float>(S);
      for (std::size_t i = 0; i < m.x.size(); ++i) m.x[i] += dt * m.vel[i];
    });
  }
}

}  // namespace

Status Pi05Head::run(const Pi05HeadInputs& in, float* chunk, kernels::ThreadPool* pool) {
  Impl& m = *impl_;
  const Pi05HeadDims& d = m.d;
  const Pi05Prefix& pf = in.prefix;
  if (pf.num_tokens < 1 || pf.num_tokens > d.max_prefix_tokens) {
    return Status::error(StatusCode::kInvalidArgument, "prefix of %d tokens outside [1, %d]", pf.num_tokens,
                         d.max_prefix_tokens);
  }
  if (pf.k == nullptr || pf.v == nullptr || in.noise == nullptr) {
    return Status::error(StatusCode::kInvalidArgument, "prefix K/V and noise are required");
  }
  if (pool != nullptr && pool->size() > m.threads) {
    return Status::error(StatusCode::kInvalidArgument,
                         "thread pool of %d larger than the %d threads the head was loaded for", pool->size(),
                         m.threads);
  }
  int valid = pf.num_tokens;
  if (pf.valid != nullptr) {
    valid = 0;
    for (int t = 0; t < pf.num_tokens; ++t) valid += pf.valid[t] != 0 ? 1 : 0;
  }
  if (valid == 0)
    return Status::error(StatusCode::kInvalidArgument, "prefix of %d tokens has none valid", pf.num_tokens);
  Pass p;
  p.in = &in;
  p.pool = pool;
  p.prefix_tokens = pf.num_tokens;
  p.valid_tokens = valid;
  // The mask is part of the sample: the same id with another token count is a new observation.
  p.new_prefix = pf.sample_id == 0 || pf.sample_id != m.cached_sample || pf.num_tokens != m.cached_tokens ||
                 valid != m.cached_valid;
  p.spatial = in.displacement_m != nullptr;
  RunExec x;
  forward(m, p, x);
  if (!x.attention_ok || !x.ok) {
    m.cached_sample = 0;  // the action rows of the cache are half-written; the prefix rows are whole, but be safe
    return Status::error(StatusCode::kInternal, !x.attention_ok ? "attention shape out of range"
                                                                : "a kernel refused its operands (weights packed for "
                                                                  "an ISA this build lacks?)");
  }
  std::copy(m.x.begin(), m.x.end(), chunk);
  return Status::ok();
}

HeadCost Pi05Head::cost(int prefix_tokens, bool prefix_cached, int valid_tokens) const {
  Pass p;
  p.prefix_tokens = prefix_tokens;
  p.valid_tokens = valid_tokens >= 0 ? valid_tokens : prefix_tokens;
  p.new_prefix = !prefix_cached;
  p.spatial = true;
  CostExec x;
  x.width = impl_->d.heads * impl_->d.head_dim;
  x.kv_width = impl_->kv_width;
  forward(*impl_, p, x);
  return x.c;
}

}  // namespace pointact::models
