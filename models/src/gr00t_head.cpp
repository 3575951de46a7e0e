#include "pointact/models/gr00t_head.h"

#include <algorithm>
#include <cmath>

#include "gr00t_head_impl.h"
#include "head_exec.h"
#include "pointact/core/clock.h"
#include "pointact/kernels/attention.h"
#include "pointact/kernels/ops.h"

namespace pointact::models {

using kernels::Activation;

Gr00tHead::~Gr00tHead() = default;

bool compute_step_constants(Gr00tHead::Impl& m) {
  const Gr00tHeadDims& d = m.d;
  const int hd = d.hidden;
  kernels::ThreadPool* pool = nullptr;
  bool ok = true;
  for (int step = 0; step < d.num_steps; ++step) {
    const float tb = static_cast<float>(static_cast<int>(static_cast<double>(step) / d.num_steps * d.num_buckets));
    // diffusers Timesteps(flip_sin_to_cos, shift 1): [cos, sin], f_i = e^(−ln(1e4)·i/(half−1)).
    const int half_t = d.timestep_in / 2;
    for (int i = 0; i < half_t; ++i) {
      const float f = std::exp(-std::log(10000.0f) * static_cast<float>(i) / static_cast<float>(half_t - 1));
      m.proj[i] = std::cos(tb * f);
      m.proj[half_t + i] = std::sin(tb * f);
    }
    float* temb = m.temb_steps.data() + static_cast<std::size_t>(step) * hd;
    ok &= apply(m.t1, m.proj.data(), 1, d.timestep_in, m.h.data(), hd, Activation::kSilu, m.qws, pool);
    ok &= apply(m.t2, m.h.data(), 1, hd, temb, hd, Activation::kNone, m.qws, pool);
    // Action encoder τ = [sin, cos], f_i = e^(−i·ln(1e4)/half).
    float* tau = m.tau_steps.data() + static_cast<std::size_t>(step) * hd;
    const int half = hd / 2;
    for (int i = 0; i < half; ++i) {
      const float f = std::exp(-static_cast<float>(i) * std::log(10000.0f) / static_cast<float>(half));
      tau[i] = std::sin(tb * f);
      tau[half + i] = std::cos(tb * f);
    }
  }

  return ok;
}

namespace {

// One pass of the head, described once and walked two ways: RunExec performs every op (run()), CostExec
// only counts what each linear and attention would do (cost()). The same traversal serves both, so the
// benchmark floors cannot drift from what run() does.
struct Pass {
  const Gr00tHeadInputs* in = nullptr;  // null when counting
  kernels::ThreadPool* pool = nullptr;
  int num_vl = 0;
  bool new_vl = true;                   // vlln and the cross-attention K/V run this call
  bool spatial = true;                  // the spatial MLP runs (a displacement is given)
  int text_keys = -1, image_keys = -1;  // counting: attended keys of the text / image blocks (−1: num_vl)
};

HeadPart part_of(const Gr00tHead::Impl& m, const Linear* l) {
  if (l == &m.sp1 || l == &m.sp2) return HeadPart::kSpatial;
  if (l == &m.proj_out_1) return HeadPart::kAdaLn;
  for (const auto& b : m.blocks) {
    if (l == &b.ada) return HeadPart::kAdaLn;
    if (l == &b.ff0 || l == &b.ff2) return HeadPart::kFfn;
    if (l == &b.k || l == &b.v) return b.cross ? HeadPart::kCrossKv : HeadPart::kAttnLinears;
    if (l == &b.q || l == &b.o) return HeadPart::kAttnLinears;
  }
  return HeadPart::kCodec;
}

// RunExec with a clock around every op.
struct ProfileExec : RunExec {
  const Gr00tHead::Impl* m = nullptr;
  Gr00tHeadProfile* prof = nullptr;
  template <class F>
  void linear(const Linear& l, double rows, F&& call) {
    const std::int64_t t0 = core::monotonic_ns();
    ok &= call();
    Gr00tHeadProfile::Part& p = prof->parts[static_cast<int>(part_of(*m, &l))];
    p.ns += static_cast<double>(core::monotonic_ns() - t0);
    add_linear_cost(l, rows, &p.work);
    ++p.calls;
  }
  template <class F>
  void compute(F&& f) {
    const std::int64_t t0 = core::monotonic_ns();
    f();
    Gr00tHeadProfile::Part& p = prof->parts[static_cast<int>(HeadPart::kElementwise)];
    p.ns += static_cast<double>(core::monotonic_ns() - t0);
    ++p.calls;
  }
  template <class F>
  void attention(double queries, double keys, F&& call) {
    const std::int64_t t0 = core::monotonic_ns();
    attention_ok &= call();
    Gr00tHeadProfile::Part& p = prof->parts[static_cast<int>(HeadPart::kAttention)];
    p.ns += static_cast<double>(core::monotonic_ns() - t0);
    add_attention_cost(queries, keys, m->d.hidden, m->d.hidden, &p.work);  // as cost()'s
    ++p.calls;
  }
};

template <class Exec>
void forward(Gr00tHead::Impl& m, const Pass& p, Exec& x) {
  const Gr00tHeadDims& d = m.d;
  const Gr00tHeadInputs* in = p.in;
  kernels::ThreadPool* pool = p.pool;
  const int hd = d.hidden, H = d.horizon, T = 1 + H, Lv = p.num_vl;

  // Once per VL sample: vlln and the cross-attention K/V (constant across the Euler steps and across ticks
  // until the backbone sends a new sample, with the same masks). Once per call: the state token, the
  // spatial embedding.
  // A text block attends only the text tokens (¬image ∧ attended), an image block only the image tokens,
  // so each computes K and V for those rows alone (the others never reach its softmax): m.vl holds the
  // normalised text rows, then the image rows, each in token order. The run takes the counts from the
  // masks (or the cached sample's); the counting pass from p.
  int text_keys = p.text_keys >= 0 ? p.text_keys : Lv, image_keys = p.image_keys >= 0 ? p.image_keys : Lv;
  if (in != nullptr) {
    text_keys = m.cached_text_keys;
    image_keys = m.cached_image_keys;
  }
  if (p.new_vl) {
    x.compute([&] {
      int r = 0;
      for (const bool image : {false, true}) {
        for (int t = 0; t < Lv; ++t) {
          if (in->attention_mask[t] == 0 || (in->image_mask[t] != 0) != image) continue;
          kernels::layer_norm(in->vl + static_cast<std::size_t>(t) * d.vl_width, 1, d.vl_width, d.vl_width,
                              m.vlln_w.data(), m.vlln_b.data(), 1e-5f,
                              m.vl.data() + static_cast<std::size_t>(r) * d.vl_width, d.vl_width, m.isa);
          ++r;
        }
        if (image) {
          image_keys = r - text_keys;
        } else {
          text_keys = r;
        }
      }
    });
  }
  x.linear(m.state1, 1, [&] {
    return apply(m.state1, in->state, 1, d.state_dim, m.h.data(), d.state_hidden, Activation::kRelu, m.qws, pool);
  });
  x.linear(m.state2, 1, [&] {
    return apply(m.state2, m.h.data(), 1, d.state_hidden, m.state_feat.data(), hd, Activation::kNone, m.qws, pool);
  });
  if (p.new_vl) {
    // Every cross block's K and V read rows of the same VL features: W8A8 quantises them once for all of
    // them (the first call), not once per linear (32 times per new sample).
    kernels::QActivations vlq;
    bool vl_quantised = false;
    auto cross_kv = [&](const Linear& l, int row0, int rows, float* out) {
      const float* xr = m.vl.data() + static_cast<std::size_t>(row0) * d.vl_width;
      if (l.kind != Kind::kW8A8) return apply(l, xr, rows, d.vl_width, out, hd, Activation::kNone, m.qws, pool);
      if (!vl_quantised) {
        vlq = quantise_input(l, m.vl.data(), text_keys + image_keys, d.vl_width, m.vlq);
        vl_quantised = true;
      }
      kernels::QActivations part = vlq;  // rows are quantised independently: a range of them is theirs
      part.data += static_cast<std::size_t>(row0) * vlq.k_padded;
      part.scale += row0;
      part.m = rows;
      return apply_quantised(l, part, out, hd, Activation::kNone, m.qws, pool);
    };
    int c = 0;
    for (const auto& blk : m.blocks) {
      if (!blk.cross) continue;
      const bool text = blk.mask == KeyMask::kText;
      const int row0 = text ? 0 : text_keys, rows = text ? text_keys : image_keys;
      if (rows > 0) {
        x.linear(blk.k, rows, [&] { return cross_kv(blk.k, row0, rows, m.cross_k[c].data()); });
        x.linear(blk.v, rows, [&] { return cross_kv(blk.v, row0, rows, m.cross_v[c].data()); });
      }
      ++c;
    }
    x.compute([&] {
      m.cached_vl_sample = in->vl_sample_id;
      m.cached_num_vl = Lv;
      m.cached_text_keys = text_keys;
      m.cached_image_keys = image_keys;
      std::copy(in->image_mask, in->image_mask + Lv, m.cached_image_mask);
      std::copy(in->attention_mask, in->attention_mask + Lv, m.cached_attention_mask);
    });
  }
  x.compute([&] { std::fill(m.zspatial.begin(), m.zspatial.end(), 0.0f); });
  if (p.spatial && d.spatial_hidden > 0) {
    x.linear(m.sp1, 1, [&] {
      return apply(m.sp1, in->displacement_m, 1, 3, m.spatial_h.data(), d.spatial_hidden, Activation::kRelu, m.qws,
                   pool);
    });
    x.linear(m.sp2, 1, [&] {
      return apply(m.sp2, m.spatial_h.data(), 1, d.spatial_hidden, m.zspatial.data(), hd, Activation::kNone, m.qws,
                   pool);
    });
  }

  x.compute([&] { std::copy(in->noise, in->noise + static_cast<std::size_t>(H) * d.action_dim, m.x.begin()); });

  // Every AdaLN regression for every Euler step, in one pass: cond depends on the step (temb) and the
  // call (z_spatial) but not on the flow's state, so each regression's weights stream once per chunk
  // (M = num_steps) instead of once per step (they were 10 % of the chunk's time, at M = 1).
  const int S = d.num_steps;
  x.compute([&] {
    // The paper's injection: every AdaLN consumer regresses from cond = temb + z_spatial.
    for (int step = 0; step < S; ++step) {
      const float* temb = m.temb_steps.data() + static_cast<std::size_t>(step) * hd;
      float* sc = m.silu_cond.data() + static_cast<std::size_t>(step) * hd;
      for (int c = 0; c < hd; ++c) sc[c] = temb[c] + m.zspatial[c];
    }
    kernels::silu(m.silu_cond.data(), m.silu_cond.size());
    // For the consumers the metadata leaves without injection.
    std::copy(m.temb_steps.begin(), m.temb_steps.end(), m.silu_temb.begin());
    kernels::silu(m.silu_temb.data(), m.silu_temb.size());
  });
  const std::size_t mod_stride = static_cast<std::size_t>(S) * 2 * hd;  // one regression's outputs
  for (std::size_t b = 0; b < m.blocks.size(); ++b) {
    const auto& blk = m.blocks[b];
    x.linear(blk.ada, S, [&] {
      return apply(blk.ada, blk.spatial ? m.silu_cond.data() : m.silu_temb.data(), S, hd, m.mod.data() + b * mod_stride,
                   2 * hd, Activation::kNone, m.qws, pool);
    });
  }
  float* mod_final = m.mod.data() + m.blocks.size() * mod_stride;
  x.linear(m.proj_out_1, S, [&] {
    return apply(m.proj_out_1, m.final_spatial ? m.silu_cond.data() : m.silu_temb.data(), S, hd, mod_final, 2 * hd,
                 Activation::kNone, m.qws, pool);
  });

  const float scale = 1.0f / std::sqrt(static_cast<float>(d.head_dim));
  for (int step = 0; step < d.num_steps; ++step) {
    const float* tau = m.tau_steps.data() + static_cast<std::size_t>(step) * hd;

    // Action encoder: W3(swish(W2([W1(x), τ]))) + pos; τ = [sin, cos], f_i = e^(−i·ln(1e4)/half).
    x.linear(m.act1, H, [&] {
      return apply(m.act1, m.x.data(), H, d.action_dim, m.a.data(), hd, Activation::kNone, m.qws, pool);
    });
    x.compute([&] {
      for (int r = 0; r < H; ++r) {
        std::copy(m.a.begin() + static_cast<std::ptrdiff_t>(r) * hd,
                  m.a.begin() + static_cast<std::ptrdiff_t>(r + 1) * hd,
                  m.catbuf.begin() + static_cast<std::ptrdiff_t>(r) * 2 * hd);
        std::copy(tau, tau + hd, m.catbuf.begin() + static_cast<std::ptrdiff_t>(r) * 2 * hd + hd);
      }
    });
    x.linear(m.act2, H,
             [&] { return apply(m.act2, m.catbuf.data(), H, 2 * hd, m.h.data(), hd, Activation::kSilu, m.qws, pool); });
    float* af = m.z.data() + hd;  // action tokens follow the state token
    x.linear(m.act3, H, [&] { return apply(m.act3, m.h.data(), H, hd, af, hd, Activation::kNone, m.qws, pool); });
    x.compute([&] {
      kernels::add_inplace(af, m.pos_emb.data(), static_cast<std::size_t>(H) * hd);
      std::copy(m.state_feat.begin(), m.state_feat.end(), m.z.begin());
    });

    int cross_index = 0;
    for (std::size_t b = 0; b < m.blocks.size(); ++b) {
      const auto& blk = m.blocks[b];
      const float* mod = m.mod.data() + b * mod_stride + static_cast<std::size_t>(step) * 2 * hd;
      // Blocks: scale = e[:hidden], shift = e[hidden:].
      x.compute([&] {
        for_rows(pool, T, [&](int r0, int r1) {
          float* hn = m.hn.data() + static_cast<std::size_t>(r0) * hd;
          kernels::layer_norm(m.z.data() + static_cast<std::size_t>(r0) * hd, r1 - r0, hd, hd, nullptr, nullptr, 1e-5f,
                              hn, hd, m.isa);
          kernels::adaln_modulate(hn, r1 - r0, hd, hd, mod, mod + hd);
        });
      });
      x.linear(blk.q, T,
               [&] { return apply(blk.q, m.hn.data(), T, hd, m.q.data(), hd, Activation::kNone, m.qws, pool); });
      kernels::AttentionShape shape{T, T, d.heads, d.head_dim, hd, hd, hd, hd};
      if (blk.cross) {
        // The block's own keys, compacted (no mask): the bits of attention() over all of them with the mask.
        const int ci = cross_index++;
        const int keys = blk.mask == KeyMask::kText ? text_keys : image_keys;
        shape.num_keys = keys;
        x.attention(T, keys, [&] {
          if (keys == 0) {  // every key masked: zeros, as attention() defines it
            std::fill(m.attn.begin(), m.attn.begin() + static_cast<std::ptrdiff_t>(T) * hd, 0.0f);
            return true;
          }
          return kernels::attention(shape, m.q.data(), m.cross_k[ci].data(), m.cross_v[ci].data(), nullptr, scale,
                                    m.attn.data(), m.scratch.data(), pool, m.isa);
        });
      } else {
        // q, k and v read the same normed rows: quantised once, by q's qlinear.
        x.linear(blk.k, T, [&] {
          return apply_same_input(blk.k, blk.q, m.hn.data(), T, hd, m.kv_k.data(), hd, Activation::kNone, m.qws, pool);
        });
        x.linear(blk.v, T, [&] {
          return apply_same_input(blk.v, blk.q, m.hn.data(), T, hd, m.kv_v.data(), hd, Activation::kNone, m.qws, pool);
        });
        x.attention(T, T, [&] {
          return kernels::attention(shape, m.q.data(), m.kv_k.data(), m.kv_v.data(), nullptr, scale, m.attn.data(),
                                    m.scratch.data(), pool, m.isa);
        });
      }
      x.linear(blk.o, T,
               [&] { return apply(blk.o, m.attn.data(), T, hd, m.tmp.data(), hd, Activation::kNone, m.qws, pool); });
      x.compute([&] {
        for_rows(pool, T, [&](int r0, int r1) {
          float* z = m.z.data() + static_cast<std::size_t>(r0) * hd;
          kernels::add_inplace(z, m.tmp.data() + static_cast<std::size_t>(r0) * hd,
                               static_cast<std::size_t>(r1 - r0) * hd);
          kernels::layer_norm(z, r1 - r0, hd, hd, nullptr, nullptr, 1e-5f,
                              m.hn.data() + static_cast<std::size_t>(r0) * hd, hd, m.isa);
        });
      });
      // Both feed-forward linears in one call (one job on a pool); ff2's entry only counts its cost.
      x.linear(blk.ff0, T, [&] {
        return apply_ffn(blk.ff0, blk.ff2, m.hn.data(), T, hd, m.ff.data(), d.ffn, m.tmp.data(), hd,
                         Activation::kGeluTanh, m.qws, pool);
      });
      x.linear(blk.ff2, T, [] { return true; });
      x.compute([&] {
        for_rows(pool, T, [&](int r0, int r1) {
          kernels::add_inplace(m.z.data() + static_cast<std::size_t>(r0) * hd,
                               m.tmp.data() + static_cast<std::size_t>(r0) * hd,
                               static_cast<std::size_t>(r1 - r0) * hd);
        });
      });
    }
    // Final layer: shift = e[:hidden], scale = e[hidden:] (the opposite order from the blocks).
    x.compute([&] {
      const float* mod = mod_final + static_cast<std::size_t>(step) * 2 * hd;
      for_rows(pool, T, [&](int r0, int r1) {
        float* hn = m.hn.data() + static_cast<std::size_t>(r0) * hd;
        kernels::layer_norm(m.z.data() + static_cast<std::size_t>(r0) * hd, r1 - r0, hd, hd, nullptr, nullptr, 1e-6f,
                            hn, hd, m.isa);
        kernels::adaln_modulate(hn, r1 - r0, hd, hd, mod + hd, mod);
      });
    });
    // Only the action tokens are decoded (per-token identical to decoding all T and keeping the last H).
    x.linear(m.proj_out_2, H, [&] {
      return apply(m.proj_out_2, m.hn.data() + hd, H, hd, m.y.data(), d.out_dim, Activation::kNone, m.qws, pool);
    });
    x.linear(m.dec1, H, [&] {
      return apply(m.dec1, m.y.data(), H, d.out_dim, m.dec_h.data(), d.decoder_hidden, Activation::kRelu, m.qws, pool);
    });
    x.linear(m.dec2, H, [&] {
      return apply(m.dec2, m.dec_h.data(), H, d.decoder_hidden, m.vel.data(), d.action_dim, Activation::kNone, m.qws,
                   pool);
    });
    x.compute([&] {
      const float dt = 1.0f / static_cast<float>(d.num_steps);
      for (std::size_t i = 0; i < m.x.size(); ++i) m.x[i] += dt * m.vel[i];
    });
  }
}

}  // namespace

const char* head_part_name(HeadPart part) {
  switch (part) {
    case HeadPart::kAdaLn:
      return "AdaLN regressions (every step at once)";
    case HeadPart::kAttnLinears:
      return "q, k, v, o projections";
    case HeadPart::kCrossKv:
      return "cross-attention K/V (new VL sample)";
    case HeadPart::kFfn:
      return "feed-forward";
    case HeadPart::kCodec:
      return "state / action encoder, decoder";
    case HeadPart::kSpatial:
      return "spatial MLP";
    case HeadPart::kAttention:
      return "attention";
    case HeadPart::kElementwise:
      return "norms, modulation, adds";
    case HeadPart::kCount:
      break;
  }
  return "?";
}

HeadCost profile_work(const Gr00tHeadProfile& profile) {
  HeadCost sum;
  for (const Gr00tHeadProfile::Part& p : profile.parts) {
    sum.int8_macs += p.work.int8_macs;
    sum.fp32_macs += p.work.fp32_macs;
    sum.weight_bytes += p.work.weight_bytes;
    sum.kv_bytes += p.work.kv_bytes;
  }
  return sum;
}

Status Gr00tHead::run(const Gr00tHeadInputs& in, float* chunk, kernels::ThreadPool* pool) {
  return run_profiled(in, chunk, pool, nullptr);
}

Status Gr00tHead::run_profiled(const Gr00tHeadInputs& in, float* chunk, kernels::ThreadPool* pool,
                               Gr00tHeadProfile* profile) {
  Impl& m = *impl_;
  const Gr00tHeadDims& d = m.d;
  if (in.num_vl < 1 || in.num_vl > d.max_vl_tokens) {
    return Status::error(StatusCode::kInvalidArgument, "VL token count %d outside [1, %d]", in.num_vl, d.max_vl_tokens);
  }
  if (pool != nullptr && pool->size() > m.threads) {
    return Status::error(StatusCode::kInvalidArgument,
                         "thread pool of %d larger than the %d threads the head was loaded for", pool->size(),
                         m.threads);
  }
  Pass p;
  p.in = &in;
  p.pool = pool;
  p.num_vl = in.num_vl;
  // The cached K/V hold only the rows the sample's masks attend: other masks are a new sample.
  p.new_vl = in.vl_sample_id == 0 || in.vl_sample_id != m.cached_vl_sample || in.num_vl != m.cached_num_vl ||
             !std::equal(in.image_mask, in.image_mask + in.num_vl, m.cached_image_mask) ||
             !std::equal(in.attention_mask, in.attention_mask + in.num_vl, m.cached_attention_mask);
  p.spatial = in.displacement_m != nullptr;
  RunExec x;
  if (profile == nullptr) {
    forward(m, p, x);
  } else {
    const std::int64_t t0 = core::monotonic_ns();
    ProfileExec px;
    px.m = &m;
    px.prof = profile;
    forward(m, p, px);
    x.ok = px.ok;
    x.attention_ok = px.attention_ok;
    profile->total_ns += static_cast<double>(core::monotonic_ns() - t0);
    ++profile->runs;
  }
  if (!x.attention_ok || !x.ok) {
    m.cached_vl_sample = 0;  // the cached K/V may be half-written
    return Status::error(StatusCode::kInternal, !x.attention_ok ? "attention shape out of range"
                                                                : "a kernel refused its operands (weights packed for "
                                                                  "an ISA this build lacks?)");
  }
  std::copy(m.x.begin(), m.x.end(), chunk);
  return Status::ok();
}

Gr00tHeadCost Gr00tHead::cost(int num_vl, bool vl_cached, int text_keys, int image_keys) const {
  Pass p;
  p.num_vl = num_vl;
  p.new_vl = !vl_cached;
  p.spatial = true;
  p.text_keys = text_keys;
  p.image_keys = image_keys;
  CostExec x;
  x.width = impl_->d.hidden;
  x.kv_width = impl_->d.hidden;
  forward(*impl_, p, x);
  return x.c;
}

std::size_t Gr00tHead::spatial_embedding(const float* displacement_m, float* z, kernels::ThreadPool* pool) {
  Impl& m = *impl_;
  if (m.d.spatial_hidden <= 0) return 0;
  bool ok = apply(m.sp1, displacement_m, 1, 3, m.spatial_h.data(), m.d.spatial_hidden, Activation::kRelu, m.qws, pool);
  ok &= apply(m.sp2, m.spatial_h.data(), 1, m.d.spatial_hidden, z, m.d.hidden, Activation::kNone, m.qws, pool);
  return ok ? static_cast<std::size_t>(m.d.hidden) : 0;
}

std::int64_t Gr00tHead::dit_parameters() const { return impl_->dit_params; }
std::size_t Gr00tHead::weight_bytes() const { return impl_->weight_bytes; }
std::size_t Gr00tHead::activation_bytes() const { return impl_->arena_bytes; }

}  // namespace pointact::models
