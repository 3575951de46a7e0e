// Every DDS sample type pointactd and the arm receive, through the code that validates it: the first
// byte picks the type, the rest are the sample's bytes as they would arrive (a hostile writer controls
// all of them). robot_state, instruction and grounding go through pointactd's DDS boundary and its
// checks (a grounding that passes is lifted through a synthetic depth image); vl_features through the
// ingest conversion; π0.5's prefix_kv layers through the ingest assembly; action_chunk through the arm
// executor, which then runs for a while.
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <cstring>
#include <memory>
#include <vector>

#include "msg_convert.h"
#include "pointact/arm/executor.h"
#include "pointact/geometry/calibration_file.h"
#include "pointact/msgs/msgs.h"
#include "pointact/pipeline/grounding.h"
#include "pointact/pipeline/prefix_kv.h"
#include "pointact/pipeline/state_check.h"
#include "pointact/pipeline/vl_features.h"

namespace {

using namespace pointact;
constexpr int kW = 64, kH = 48;
constexpr std::int64_t kNow = 1'700'000'000'000'000'000;

template <class T>
std::unique_ptr<T> sample_from(const std::uint8_t* data, std::size_t size) {
  auto s = std::make_unique<T>();
  std::memset(s.get(), 0, sizeof(T));
  std::memcpy(s.get(), data, size < sizeof(T) ? size : sizeof(T));
  return s;
}

geometry::Calibration calibration() {
  geometry::Calibration c;
  c.color.width = kW;
  c.color.height = kH;
  c.color.fx = c.color.fy = 50;
  c.color.ppx = kW / 2.0;
  c.color.ppy = kH / 2.0;
  return c;
}

void fuzz_state(const std::uint8_t* d, std::size_t n) {
  const auto m = sample_from<msgs::RobotState>(d, n);
  pipeline::RobotState s;
  node::from_msg(*m, &s);
  const pipeline::StateVerdict v = pipeline::validate_robot_state(s, kNow, 100'000'000, safety::Envelope{});
  if (v.ok && (s.estop || s.fault || !std::isfinite(s.tcp_position_m[0]))) __builtin_trap();
}

void fuzz_grounding(const std::uint8_t* d, std::size_t n) {
  const auto m = sample_from<msgs::Grounding>(d, n);
  auto g = std::make_unique<pipeline::Grounding>();
  node::from_msg(*m, g.get());
  pipeline::GroundingPixels px;
  const pipeline::GroundingVerdict v = pipeline::validate_grounding(*g, true, g->episode_id, kW, kH, &px);
  if (v.reason != 0) return;
  static const geometry::Calibration calib = calibration();
  static const std::vector<std::uint16_t> depth(kW * kH, 800);
  double p_base_m[3];
  for (int r = 0; r < 2; ++r) {
    const pipeline::GroundingVerdict lifted = pipeline::lift_grounding_point(
        px.uv[r], px.mode, "fuzz", g->source_stamp_ns, depth.data(), calib, geometry::RobustDepthParams{}, p_base_m);
    if (lifted.reason == 0 &&
        !(std::isfinite(p_base_m[0]) && std::isfinite(p_base_m[1]) && std::isfinite(p_base_m[2]))) {
      __builtin_trap();
    }
  }
}

void fuzz_instruction(const std::uint8_t* d, std::size_t n) {
  const auto m = sample_from<msgs::Instruction>(d, n);
  pipeline::Instruction ins;
  node::from_msg(*m, &ins);
}

void fuzz_features(const std::uint8_t* d, std::size_t n) {
  // The header fields from the input, the masks and data from the rest of it: lengths may lie.
  if (n < 24) return;
  static const auto sample = std::make_unique<msgs::VlFeatures>();  // 1 MiB: never on the stack
  msgs::VlFeatures& m = *sample;
  std::memcpy(&m.stamp_ns, d, 8);
  std::memcpy(&m.episode_id, d + 8, 8);
  std::memcpy(&m.num_tokens, d + 16, 4);
  std::memcpy(&m.width, d + 20, 4);
  pipeline::VlFeaturesView view = node::view_of(m);
  view.data = d;
  view.data_capacity = n;
  view.data_length = static_cast<std::uint32_t>(n);
  view.dtype = n > 24 ? d[24] % 4 : 0;
  view.image_mask = d;
  view.attention_mask = d;
  view.mask_capacity = n < pipeline::kMaxVlTokens ? n : pipeline::kMaxVlTokens;
  static pipeline::VlFeaturesFrame frame = [] {
    pipeline::VlFeaturesFrame f;
    pipeline::reserve_vl_frame(32, 48, &f);
    return f;
  }();
  pipeline::convert_vl_features(view, 48, 32, 1, &frame);
  if (frame.valid) {
    for (int i = 0; i < frame.num_tokens * frame.width; ++i) {
      if (!std::isfinite(frame.data[static_cast<std::size_t>(i)])) __builtin_trap();
    }
  }
}

void fuzz_prefix(const std::uint8_t* d, std::size_t n) {
  // π0.5's per-layer prefix K/V: header fields from the input, the mask and data from the rest; an
  // observation is assembled over calls (layers, ids and lengths may lie).
  if (n < 40) return;
  static const auto sample = std::make_unique<msgs::PrefixKv>();
  msgs::PrefixKv& m = *sample;
  std::memcpy(&m.stamp_ns, d, 8);
  std::memcpy(&m.episode_id, d + 8, 8);
  std::memcpy(&m.observation_id, d + 16, 8);
  std::memcpy(&m.layer, d + 24, 4);
  std::memcpy(&m.num_layers, d + 28, 4);
  std::memcpy(&m.num_tokens, d + 32, 4);
  std::memcpy(&m.kv_width, d + 36, 4);
  pipeline::PrefixKvLayerView view = node::view_of(m);
  view.dtype = n > 40 ? d[40] % 4 : 0;
  view.valid = d;
  view.valid_capacity = n;
  view.data = d;
  view.data_capacity = n;
  view.data_length = static_cast<std::uint32_t>(n);
  const pipeline::PrefixKvShape shape{3, 4, 16};
  static pipeline::PrefixKvFrame frame = [&] {
    pipeline::PrefixKvFrame f;
    pipeline::reserve_prefix_frame(shape, &f);
    return f;
  }();
  static pipeline::PrefixKvAssembly assembly;
  static std::uint64_t id = 0;
  if (pipeline::add_prefix_layer(view, shape, ++id, &assembly, &frame) && frame.valid) {
    if (frame.num_tokens < 1 || frame.num_tokens > shape.max_tokens) __builtin_trap();
    const std::uint16_t mask = frame.bf16 ? 0x7F80 : 0x7C00;
    for (int i = 0; i < 3 * frame.num_tokens * shape.kv_width; ++i) {
      if ((frame.k[static_cast<std::size_t>(i)] & mask) == mask) __builtin_trap();  // never a non-finite value
    }
    assembly = pipeline::PrefixKvAssembly{};
  }
}

void fuzz_chunk(const std::uint8_t* d, std::size_t n) {
  const auto c = sample_from<msgs::ActionChunk>(d, n);
  arm::Executor e;
  if (!arm::Executor::create(arm::ExecutorConfig{}, &e).is_ok()) __builtin_trap();
  const double p0[3] = {0.5, 0.0, 0.3}, w0[3] = {0, 0, 0};
  e.set_measured(p0, w0, 0.04);
  arm::TimePoint at{c->observation_stamp_ns > 0 && c->observation_stamp_ns < (std::int64_t{1} << 62)
                        ? c->observation_stamp_ns + 10'000'000
                        : kNow,
                    1'000'000'000};
  char detail[160];
  (void)e.on_chunk(*c, at, detail, sizeof detail);
  for (int i = 0; i < 40; ++i) {
    at.wall_ns += 20'000'000;
    at.mono_ns += 20'000'000;
    arm::Setpoint sp;
    if (e.next(at, &sp)) {
      for (double v : sp.p_base_m) {
        if (!std::isfinite(v)) __builtin_trap();  // never a NaN setpoint
      }
    }
  }
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  if (size == 0) return 0;
  const std::uint8_t* d = data + 1;
  const std::size_t n = size - 1;
  switch (data[0] % 6) {
    case 0:
      fuzz_state(d, n);
      break;
    case 1:
      fuzz_grounding(d, n);
      break;
    case 2:
      fuzz_instruction(d, n);
      break;
    case 3:
      fuzz_features(d, n);
      break;
    case 5:
      fuzz_prefix(d, n);
      break;
    default:
      fuzz_chunk(d, n);
      break;
  }
  return 0;
}
