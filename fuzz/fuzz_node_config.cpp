// pointactd's config file (YAML): any text.
#include <cstddef>
#include <cstdint>
#include <string>

#include "pointact/node/node_config.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string text(reinterpret_cast<const char*>(data), size);
  pointact::node::NodeConfig c;
  const pointact::Status st = pointact::node::parse_node_config(text, "fuzz.yaml", "/cfg", &c);
  if (st.is_ok() && !(c.rate_hz > 0)) __builtin_trap();
  return 0;
}
