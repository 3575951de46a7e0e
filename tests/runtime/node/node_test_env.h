// Test world for the node: a small camera (64 × 48, a flat table 0.8 m away with a hole of zero depth
// on the left), its calibration and replay folder, a node config on a private DDS domain, and a peer
// that plays VLM, backbone, arm and operator over the loopback profile.
#pragma once

#include <dds/dds.h>
#include <gtest/gtest.h>

#include <atomic>
#include <chrono>
#include <cmath>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <functional>
#include <mutex>
#include <string>
#include <thread>
#include <vector>

#include "pointact/core/clock.h"
#include "pointact/dds/pointactd_peer.h"
#include "pointact/geometry/calibration_file.h"
#include "pointact/msgs/msgs.h"
#include "pointact/node/node.h"
#include "pointact/sensors/png_io.h"
#include "pointact/sensors/replay_folder.h"
#include "test_world.h"

namespace pointact::testing {

inline std::string model_path() {
  const char* m = std::getenv("POINTACT_SMALL_MODEL");
  return m != nullptr ? m : "";
}
/// The small π0.5 expert (3 layers, KV width 16, horizon 5), int8, beside the small model
/// (tests/runtime/CMakeLists.txt makes both).
inline std::string pi05_model_path() {
  const std::string m = model_path();
  return m.empty() ? m : std::filesystem::path(m).parent_path().string() + "/pi05_small_model.safetensors";
}
inline constexpr int kPi05Layers = 3, kPi05KvWidth = 16;

inline std::string make_world(const std::string& name) {
  std::string dir = std::string(::testing::TempDir()) + "/pointact_node_" + name;
  std::filesystem::remove_all(dir);
  std::filesystem::create_directories(dir + "/replay/depth");
  std::filesystem::create_directories(dir + "/replay/color");
  const geometry::Calibration c = test_calibration();
  EXPECT_TRUE(geometry::save_calibration(dir + "/calibration.yaml", c).is_ok());
  EXPECT_TRUE(geometry::save_calibration(dir + "/replay/calibration.yaml", c).is_ok());
  std::vector<std::uint16_t> depth(kW * kH, kTableMm);
  for (int v = 0; v < kH; ++v)
    for (int u = 0; u < kHoleCols; ++u) depth[v * kW + u] = 0;
  std::vector<std::uint8_t> rgb(kW * kH * 3, 128);
  std::vector<sensors::ReplayFrame> frames;
  for (int i = 0; i < 10; ++i) {
    char n[32];
    std::snprintf(n, sizeof n, "%06d.png", i);
    EXPECT_TRUE(sensors::write_png_z16(dir + "/replay/depth/" + n, kW, kH, depth.data()).is_ok());
    EXPECT_TRUE(sensors::write_png_rgb8(dir + "/replay/color/" + n, kW, kH, rgb.data()).is_ok());
    frames.push_back({1'000'000'000 + i * 33'333'333LL, std::string("depth/") + n, std::string("color/") + n});
  }
  EXPECT_TRUE(sensors::write_replay_index(dir + "/replay", frames).is_ok());
  return dir;
}

inline node::NodeConfig make_config(const std::string& dir, int domain) {
  node::NodeConfig cfg;
  cfg.model_path = model_path();
  cfg.calibration_path = dir + "/calibration.yaml";
  cfg.threads = 2;
  cfg.max_vl_tokens = 32;
  cfg.dds.domain_id = domain;
  cfg.dds.profile = "loopback";
  cfg.control_mode = "fixed_rate";
  cfg.rate_hz = 50;
  cfg.sensor_source = "replay";
  cfg.replay.folder = dir + "/replay";
  cfg.vlm_image_rate_hz = 20;
  cfg.health_rate_hz = 50;
  cfg.pipeline.state_max_age_ns = 200'000'000;
  cfg.pipeline.features_max_age_ns = 2'000'000'000;
  cfg.pipeline.grounding_frame_tolerance_ns = 20'000'000;
  // The fixture head's random weights jump up to 69 mm between steps: widen the step limits (the
  // pipeline tests check the envelope itself).
  cfg.pipeline.envelope.max_step_translation_m = 0.1;
  cfg.pipeline.envelope.max_speed_mps = 1.0;
  cfg.pipeline.envelope.max_step_rotation_rad = 0.5;
  cfg.pipeline.envelope.max_rot_speed_radps = 5.0;
  return cfg;
}

/// VLM, backbone, arm and operator in one participant on the node's domain.
class Peer {
 public:
  /// `pi05`: the backbone sends prefix K/V (π0.5 models) instead of VL features.
  explicit Peer(int domain, bool pi05 = false) : pi05_(pi05) { start(domain); }
  ~Peer() { stop(); }

  void start(int domain) {
    pp_ = dds_create_participant(static_cast<dds_domainid_t>(domain), nullptr, nullptr);
    ASSERT_GT(pp_, 0);
    const Status st = peer_.create(pp_, pi05_);
    ASSERT_TRUE(st.is_ok()) << st.message();
    feat_ = std::make_unique<msgs::VlFeatures>();
    prefix_ = std::make_unique<msgs::PrefixKv>();
    image_ = std::make_unique<msgs::CompressedImage>();
    stop_arm_ = false;
    arm_ = std::thread([this] {
      while (!stop_arm_) {
        msgs::RobotState s;
        {
          std::lock_guard<std::mutex> lock(mu_);
          s = state_;
        }
        s.stamp_ns = core::now_ns() + state_stamp_offset_ns.load();
        (void)peer_.state.write(s);  // best effort, as a real arm
        std::this_thread::sleep_for(std::chrono::milliseconds(5));
      }
    });
  }
  void stop() {
    stop_arm_ = true;
    if (arm_.joinable()) arm_.join();
    if (pp_ > 0) dds_delete(pp_);
    pp_ = 0;
  }

  void set_state(const std::function<void(msgs::RobotState*)>& f) {
    std::lock_guard<std::mutex> lock(mu_);
    f(&state_);
  }
  void instruction(std::uint64_t episode, const char* text) {
    msgs::Instruction m{};
    m.stamp_ns = core::now_ns();
    m.episode_id = episode;
    m.text_length = msgs::set_text(m.text, sizeof m.text, text);
    ASSERT_TRUE(peer_.instruction.write(m).is_ok());
  }
  void features(std::uint64_t episode, std::int64_t stamp_offset_ns = 0, float value = 0.1f) {
    std::memset(feat_.get(), 0, sizeof(msgs::VlFeatures));
    feat_->stamp_ns = core::now_ns() + stamp_offset_ns;
    feat_->episode_id = episode;
    feat_->num_tokens = kVlTokens;
    feat_->width = kVlWidth;
    feat_->dtype = static_cast<std::uint8_t>(msgs::VlDtype::kF32);
    auto* data = reinterpret_cast<float*>(feat_->data);
    for (int i = 0; i < kVlTokens * kVlWidth; ++i) data[i] = value * std::sin(0.37f * i);
    for (int i = 0; i < kVlTokens; ++i) feat_->image_mask[i] = i < 6, feat_->attention_mask[i] = 1;
    feat_->data_length = kVlTokens * kVlWidth * 4;
    ASSERT_TRUE(peer_.features.write(*feat_).is_ok());
  }
  /// One observation of π0.5 prefix K/V: every layer (bf16, `tokens` rows, the last 2 padding), or only
  /// `edit`ed ones; `edit` may change a layer's sample before it is written (a hostile or broken backbone).
  void prefix(std::uint64_t episode, std::uint64_t observation, int tokens = 20,
              const std::function<void(msgs::PrefixKv*)>& edit = {}) {
    const std::int64_t stamp = core::now_ns();
    for (int l = 0; l < kPi05Layers; ++l) {
      msgs::PrefixKv& p = *prefix_;
      std::memset(&p, 0, sizeof p);
      p.stamp_ns = stamp;
      p.episode_id = episode;
      p.observation_id = observation;
      p.layer = static_cast<std::uint32_t>(l);
      p.num_layers = kPi05Layers;
      p.num_tokens = static_cast<std::uint32_t>(tokens);
      p.kv_width = kPi05KvWidth;
      p.dtype = static_cast<std::uint8_t>(msgs::PrefixKvDtype::kBf16);
      for (int t = 0; t < tokens; ++t) p.valid[t] = t < tokens - 2 ? 1 : 0;
      const int n = 2 * tokens * kPi05KvWidth;
      for (int i = 0; i < n; ++i) {
        const float v = 0.5f * std::sin(0.31f * static_cast<float>(i + 97 * l));
        std::uint32_t bits;
        std::memcpy(&bits, &v, 4);
        const auto b = static_cast<std::uint16_t>(bits >> 16);  // truncation is a valid bf16
        std::memcpy(p.data + 2 * i, &b, 2);
      }
      p.data_length = static_cast<std::uint32_t>(2 * n);
      if (edit) edit(&p);
      ASSERT_TRUE(peer_.prefix.write(p).is_ok());
    }
  }
  /// Waits for a VLM image from the node and returns its stamp (0 on timeout).
  std::int64_t wait_image(double timeout_s = 5) {
    for (auto t0 = std::chrono::steady_clock::now();
         std::chrono::steady_clock::now() - t0 < std::chrono::duration<double>(timeout_s);) {
      if (peer_.vlm_image.take(image_.get())) return image_->stamp_ns;
      std::this_thread::sleep_for(std::chrono::milliseconds(5));
    }
    return 0;
  }
  const msgs::CompressedImage& last_image() const { return *image_; }
  /// A grounding in normalised [0, 1000] coordinates for the image stamped `stamp`.
  void grounding(std::uint64_t episode, std::int64_t stamp, double tx, double ty, double px, double py) {
    msgs::Grounding g{};
    g.source_stamp_ns = stamp;
    g.episode_id = episode;
    g.image_width = kW;
    g.image_height = kH;
    g.coord_mode = static_cast<std::uint8_t>(msgs::CoordMode::kNormalized1000);
    g.num_points = 2;
    g.points[0] = {tx, ty, static_cast<std::uint8_t>(msgs::PointRole::kTarget), {}, 0.9f};
    g.points[1] = {px, py, static_cast<std::uint8_t>(msgs::PointRole::kPlacement), {}, 0.9f};
    ASSERT_TRUE(peer_.grounding.write(g).is_ok());
  }
  /// A grounding carrying the VLM's raw reply text.
  void grounding_reply(std::uint64_t episode, std::int64_t stamp, const char* reply) {
    msgs::Grounding g{};
    g.source_stamp_ns = stamp;
    g.episode_id = episode;
    g.reply_length = msgs::set_text(g.reply, sizeof g.reply, reply);
    ASSERT_TRUE(peer_.grounding.write(g).is_ok());
  }
  bool take_chunk(msgs::ActionChunk* c) { return peer_.chunk.take(c); }
  bool take_health(msgs::Health* h) { return peer_.health.take(h); }

  std::atomic<std::int64_t> state_stamp_offset_ns{0};

 private:
  dds_entity_t pp_ = 0;
  dds::PointactdPeer peer_;
  bool pi05_ = false;
  std::unique_ptr<msgs::VlFeatures> feat_;
  std::unique_ptr<msgs::PrefixKv> prefix_;
  std::unique_ptr<msgs::CompressedImage> image_;
  std::mutex mu_;
  msgs::RobotState state_{};
  std::thread arm_;
  std::atomic<bool> stop_arm_{false};
};

/// Runs a node on its own thread until destroyed.
struct RunningNode {
  std::unique_ptr<node::Node> node;
  std::atomic<bool> stop{false};
  std::thread thread;
  int rc = -1;
  explicit RunningNode(std::unique_ptr<node::Node> n) : node(std::move(n)) {
    thread = std::thread([this] { rc = node->run(&stop); });
  }
  ~RunningNode() { shutdown(); }
  void shutdown() {
    stop = true;
    if (thread.joinable()) thread.join();
  }
};

/// Polls `cond` every 5 ms for up to `timeout_s`.
inline bool eventually(const std::function<bool()>& cond, double timeout_s = 10) {
  for (auto t0 = std::chrono::steady_clock::now();
       std::chrono::steady_clock::now() - t0 < std::chrono::duration<double>(timeout_s);) {
    if (cond()) return true;
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
  }
  return false;
}

inline void default_state(msgs::RobotState* s) {
  *s = msgs::RobotState{};
  s->tcp_position_m[0] = 0.4;
  s->tcp_position_m[2] = 0.3;
  s->finger_width_m[0] = s->finger_width_m[1] = 0.04;  // open
}

}  // namespace pointact::testing
