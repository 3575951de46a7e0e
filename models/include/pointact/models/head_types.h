// What the action heads (GR00T N1.6's DiT, π0.5's Gemma expert) share: the precision chosen at load,
// and the work of one call counted from the loaded linears, from which the benchmarks derive floors.
#pragma once

namespace pointact::models {

enum class Precision {
  kFp32,  ///< every linear in fp32
  kInt8,  ///< W8A8 token linears, int8 weight-only conditioning regressions, the rest fp32
};

/// Work of one run() call, counted from the loaded linears (for benchmark floors).
struct HeadCost {
  double int8_macs = 0;     ///< multiply-accumulates in W8A8 linears (int8 dot-product units)
  double fp32_macs = 0;     ///< fp32 linears, int8 weight-only GEMVs (dequantised to fp32) and attention
  double weight_bytes = 0;  ///< packed weight bytes streamed, each linear counted once per application
  double kv_bytes = 0;      ///< K and V the attention reads (fp32, each attended key once per query block)
};

}  // namespace pointact::models
