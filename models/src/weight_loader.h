// Reads the head's weights as fp32 from a GR00T N1.6 checkpoint (embodiment layers W[E, in, out],
// sliced to one embodiment) or a pointact device model (every linear canonical [out, in], `.weight` F32
// or `.qweight` I8 + `.scale`), checking each name, shape and dtype, and packs them into Linears. The
// first failure is kept in `error`; converting, every tensor goes to the recorder as stored.
#pragma once

#include <cmath>
#include <cstring>
#include <set>
#include <string>
#include <vector>

#include "linear.h"
#include "pointact/kernels/ops.h"
#include "pointact/models/safetensors.h"
#include "pointact/models/tensor_recorder.h"

namespace pointact::models {

inline std::string shape_str(const std::vector<std::int64_t>& s) {
  std::string r = "[";
  for (std::size_t i = 0; i < s.size(); ++i) r += (i ? ", " : "") + std::to_string(s[i]);
  return r + "]";
}

template <class T>
void record(TensorRecorder* r, const std::string& name, DType dtype, const std::vector<std::int64_t>& shape,
            const std::vector<T>& v) {
  if (r != nullptr) r->tensor(name, dtype, shape, v.data(), v.size() * sizeof(T));
}

struct Loader {
  const Checkpoint& ck;
  std::string error;
  bool device = false;
  TensorRecorder* recorder = nullptr;
  std::set<std::string> used;
  WeightStore& store;  ///< where packed linears go (the head's)

  // Packed storage for one linear from the store; records an error (and returns null) when out of memory.
  unsigned char* packed_storage(const std::string& prefix, std::size_t bytes) {
    unsigned char* p = store_bytes(&store, bytes);
    if (p == nullptr) error = "out of memory packing '" + prefix + "' (" + std::to_string(bytes) + " bytes)";
    return p;
  }

  const TensorView* get(const std::string& name, const std::vector<std::int64_t>& shape, bool int8 = false) {
    if (!error.empty()) return nullptr;
    const TensorView* t = ck.find(name);
    if (t == nullptr) {
      error = "tensor '" + name + "' is missing (expected " + shape_str(shape) + ")";
      return nullptr;
    }
    used.insert(name);
    if (t->shape != shape) {
      error = "tensor '" + name + "': expected shape " + shape_str(shape) + ", found " + t->describe();
      return nullptr;
    }
    const bool is_float = t->dtype == DType::kF32 || t->dtype == DType::kBF16 || t->dtype == DType::kF16;
    if (int8 ? t->dtype != DType::kI8 : !is_float) {
      error = "tensor '" + name + "': expected " + (int8 ? "I8" : "F32, BF16 or F16") + ", found " + t->describe();
      return nullptr;
    }
    return t;
  }

  // Element `index` … `index + count` of a tensor, converted to fp32.
  std::vector<float> floats(const TensorView* t, std::size_t index, std::size_t count) {
    if (t == nullptr || !error.empty()) return std::vector<float>();
    std::vector<float> out(count);
    switch (t->dtype) {
      case DType::kF32:
        std::memcpy(out.data(), static_cast<const float*>(t->data) + index, 4 * count);
        break;
      case DType::kBF16:
        kernels::bf16_to_f32(static_cast<const std::uint16_t*>(t->data) + index, out.data(), count);
        break;
      case DType::kF16:
        kernels::f16_to_f32(static_cast<const std::uint16_t*>(t->data) + index, out.data(), count);
        break;
      case DType::kI8:
      case DType::kI32:
        break;  // refused by the shape/dtype check before any conversion
    }
    for (float v : out) {
      if (!std::isfinite(v)) {
        error = "tensor '" + t->name + "' holds a non-finite value (NaN or infinity)";
        break;
      }
    }
    return out;
  }

  std::vector<float> vec(const std::string& name, std::int64_t n) {
    std::vector<float> v = floats(get(name, {n}), 0, n);
    record(recorder, name, DType::kF32, {n}, v);
    return v;
  }

  // Packs (and, converting, records) one linear from fp32 weights, quantising when `kind` asks for int8.
  // has_bias false: a linear without bias (Gemma's); `bias` is zeros and the device model stores none.
  Linear pack(kernels::Isa isa, const std::string& prefix, const std::vector<float>& w_out_in,
              const std::vector<float>& bias, int out, int in, Kind kind, bool has_bias = true) {
    Linear l;
    if (!error.empty()) return l;  // the weights were not read: never pack from them
    l.in = in;
    l.out = out;
    l.kind = kind;
    if (kind == Kind::kF32) {
      unsigned char* buf = packed_storage(prefix, kernels::packed_sweights_bytes(isa, out, in));
      if (buf == nullptr) return Linear{};
      l.w = kernels::pack_sweights(isa, w_out_in.data(), bias.data(), out, in, buf);
      record(recorder, prefix + ".weight", DType::kF32, {out, in}, w_out_in);
      if (has_bias) record(recorder, prefix + ".bias", DType::kF32, {out}, bias);
      return l;
    }
    std::vector<std::int8_t> q;
    std::vector<float> scale;
    quantize_per_channel(w_out_in, out, in, &q, &scale);
    if (recorder != nullptr) {
      double num = 0, den = 0;
      for (int o = 0; o < out; ++o) {
        for (int i = 0; i < in; ++i) {
          const double w = w_out_in[static_cast<std::size_t>(o) * in + i];
          const double e = w - static_cast<double>(q[static_cast<std::size_t>(o) * in + i]) * scale[o];
          num += e * e;
          den += w * w;
        }
      }
      recorder->quantised(prefix, den > 0 ? std::sqrt(num / den) : 0.0);
      record(recorder, prefix + ".qweight", DType::kI8, {out, in}, q);
      record(recorder, prefix + ".scale", DType::kF32, {out}, scale);
      if (has_bias) record(recorder, prefix + ".bias", DType::kF32, {out}, bias);
    }
    return pack_int8(isa, prefix, q, scale, bias, out, in, kind);
  }

  Linear pack_int8(kernels::Isa isa, const std::string& prefix, const std::vector<std::int8_t>& q,
                   const std::vector<float>& scale, const std::vector<float>& bias, int out, int in, Kind kind) {
    Linear l;
    l.in = in;
    l.out = out;
    l.kind = kind;
    const bool w8a8 = kind == Kind::kW8A8;
    unsigned char* buf = packed_storage(
        prefix, w8a8 ? kernels::packed_qweights_bytes(isa, out, in) : kernels::packed_wweights_bytes(isa, out, in));
    if (buf == nullptr) return Linear{};
    if (w8a8) {
      l.qw = kernels::pack_qweights(isa, q.data(), scale.data(), bias.data(), out, in, buf);
    } else {
      l.ww = kernels::pack_wweights(isa, q.data(), scale.data(), bias.data(), out, in, buf);
    }
    return l;
  }

  // A device model's linear: int8 as stored (no requantisation), dequantised for the fp32 path.
  Linear device_linear(kernels::Isa isa, const std::string& prefix, int out, int in, Kind kind, bool has_bias = true) {
    if (error.empty() && ck.find(prefix + ".qweight") == nullptr && ck.find(prefix + ".weight") == nullptr) {
      error = "tensor '" + prefix + ".qweight' (int8) or '" + prefix + ".weight' (fp32) is missing (expected [" +
              std::to_string(out) + ", " + std::to_string(in) + "])";
      return Linear{};
    }
    const std::vector<float> bias =
        has_bias ? floats(get(prefix + ".bias", {out}), 0, out) : std::vector<float>(static_cast<std::size_t>(out));
    if (!error.empty()) return Linear{};
    if (ck.find(prefix + ".qweight") == nullptr) {
      const TensorView* w = get(prefix + ".weight", {out, in});
      return pack(isa, prefix, floats(w, 0, static_cast<std::size_t>(out) * in), bias, out, in, kind, has_bias);
    }
    const TensorView* qt = get(prefix + ".qweight", {out, in}, true);
    const std::vector<float> scale = floats(get(prefix + ".scale", {out}), 0, out);
    if (qt == nullptr || !error.empty()) return Linear{};
    const auto* qd = static_cast<const std::int8_t*>(qt->data);
    std::vector<std::int8_t> q(qd, qd + static_cast<std::size_t>(out) * in);
    if (kind != Kind::kF32) return pack_int8(isa, prefix, q, scale, bias, out, in, kind);
    std::vector<float> w(q.size());
    for (int o = 0; o < out; ++o) {
      for (int i = 0; i < in; ++i)
        w[static_cast<std::size_t>(o) * in + i] = q[static_cast<std::size_t>(o) * in + i] * scale[o];
    }
    return pack(isa, prefix, w, bias, out, in, Kind::kF32, has_bias);
  }

  // nn.Linear: prefix.weight [out, in], prefix.bias [out] (none when !has_bias).
  Linear linear(kernels::Isa isa, const std::string& prefix, int out, int in, Kind kind = Kind::kF32,
                bool has_bias = true) {
    if (device) return device_linear(isa, prefix, out, in, kind, has_bias);
    const TensorView* w = get(prefix + ".weight", {out, in});
    const std::vector<float> wf = floats(w, 0, static_cast<std::size_t>(out) * in);
    const std::vector<float> b =
        has_bias ? floats(get(prefix + ".bias", {out}), 0, out) : std::vector<float>(static_cast<std::size_t>(out));
    if (!error.empty()) return Linear{};
    return pack(isa, prefix, wf, b, out, in, kind, has_bias);
  }

  // CategorySpecificLinear: prefix.W [E, in, out], prefix.b [E, out]; slice `eid`, transpose to [out, in].
  // In a device model the slice is already stored as a canonical linear under the same prefix.
  Linear category(kernels::Isa isa, const std::string& prefix, int E, int eid, int in, int out,
                  Kind kind = Kind::kF32) {
    if (device) return device_linear(isa, prefix, out, in, kind);
    const TensorView* w = get(prefix + ".W", {E, in, out});
    const TensorView* b = get(prefix + ".b", {E, out});
    if (!error.empty()) return Linear{};
    const std::vector<float> slice =
        floats(w, static_cast<std::size_t>(eid) * in * out, static_cast<std::size_t>(in) * out);
    std::vector<float> t(static_cast<std::size_t>(out) * in);
    for (int i = 0; i < in; ++i) {
      for (int o = 0; o < out; ++o)
        t[static_cast<std::size_t>(o) * in + i] = slice[static_cast<std::size_t>(i) * out + o];
    }
    return pack(isa, prefix, t, floats(b, static_cast<std::size_t>(eid) * out, out), out, in, kind);
  }
};

}  // namespace pointact::models
