// What the demo and the soak share: the rig's side of a running system. One DDS participant (camera,
// robot state, VL features, instruction; chunk, health and grounding readers), the EGL renderer, the
// stand-in VLM server answering from the oracle, and pointactd and pointact-vlm as child processes.
#pragma once

#include <sys/types.h>

#include <atomic>
#include <cstdint>
#include <deque>
#include <memory>
#include <mutex>
#include <random>
#include <string>
#include <vector>

#include "camera_publisher.h"
#include "demo_types.h"
#include "pointact/arm/arm_loop.h"
#include "pointact/dds/participant.h"
#include "pointact/dds/pointactd_peer.h"
#include "pointact/rig/backbone_sim.h"
#include "pointact/rig/renderer.h"
#include "pointact/rig/scene.h"
#include "pointact/rig/vlm_server.h"
#include "pointact/vlm/reply_format.h"
#include "pointactd_process.h"

namespace pointact::rig {

struct SessionOptions {
  std::string pointactd, pointact_vlm, model, out;
  std::string security;  ///< DDS Security folder (pointact-security init --rig); "" none
  std::string vlm_format = "qwen3vl";
  int domain = 90;
  int vl_width = 48;
  bool lockstep = false;              ///< pointactd in control.mode lockstep: the rig sends sim_tick and owns the time
  bool allow_no_spatial_mlp = false;  ///< pointactd also runs a baseline model without the spatial MLP
};

/// The value after the option at args[*i], advancing *i; nullptr (after printing why) when there is none.
const std::string* option_value(const char* tool, const std::vector<std::string>& args, std::size_t* i);
/// One option of the shared set at args[*i] (--pointactd, --pointact-vlm, --model, --out, --domain,
/// --vl-width, --vlm-format, --security), advancing *i past its value. False (after printing why) for
/// an unknown option or a missing or bad value.
bool parse_session_option(const char* tool, const std::vector<std::string>& args, std::size_t* i, SessionOptions* o);
/// The required options are there (else prints why, false); relative model and security paths are made
/// absolute (the children run with --config from OUT).
bool finish_session_options(const char* tool, SessionOptions* o);

/// A rendered frame as the oracle answers from it.
struct StoredFrame {
  std::int64_t stamp_ns = 0;
  std::vector<std::uint8_t> mask;
  std::vector<std::uint8_t> rgb;
  Scene scene;
};

/// The simulated arm shared between the episode loop (physics, state, rendering) and the executor's
/// 500 Hz loop (measured pose in, setpoints out); the three functions are an arm::ArmLoopIo's.
struct SharedArm {
  std::mutex mu;
  ArmSim* arm = nullptr;
  bool print_events = true;                          ///< the executor's event lines on stdout (else only counted)
  std::atomic<std::uint64_t> events{0};              ///< event lines the executor logged (refusals, stops)
  std::atomic<std::uint64_t> tracking_setpoints{0};  ///< setpoints given while following a motion chunk
  static bool measure(void* ctx, arm::MeasuredPose* out);
  static void sink(void* ctx, const arm::Setpoint& sp);
  static void log(void* ctx, const char* line);
  arm::ArmLoopIo io();
};

/// The file's text, or why it cannot be read (for start-up failures of the children).
std::string read_log(const std::string& path);

class RigSession {
 public:
  /// Renderer, participant, VLM server, pointact-vlm and pointactd, then waits until pointactd's chunk
  /// and health writers and the bridge's grounding writer are matched. Prints what failed; false then.
  bool start(const SessionOptions& options, const char* tool);
  /// Stops pointactd and pointact-vlm (pointactd's CPU time is then in pointactd.cpu_s).
  void stop();

  /// The episode the oracle answers for (a copy: the caller may change its own afterwards).
  void begin_episode(const EpisodeSpec& spec, int target_idx, int place_idx);
  /// The oracle stops answering (until the next begin_episode).
  void end_episode();
  /// Keeps the frame for the oracle (the newest 40).
  void remember_frame(StoredFrame frame);

  const SessionOptions& options() const { return opt_; }
  /// CPU model and count, for reports.
  static std::string machine_description();

  dds::Participant pp;
  dds::PointactdPeer peer;
  CameraPublisher cam;
  PointactdProcess pointactd;
  std::int64_t pointactd_started_mono_ns = 0;
  std::unique_ptr<Renderer> renderer;
  std::unique_ptr<msgs::VlFeatures> features = std::make_unique<msgs::VlFeatures>();
  /// The model's backbone input, read from the device model at start: π0.5's prefix K/V (per layer) or
  /// GR00T's VL features.
  bool pi05 = false;
  PrefixConfig prefix_cfg;
  std::unique_ptr<msgs::PrefixKv> prefix = std::make_unique<msgs::PrefixKv>();
  std::uint64_t prefix_observation = 0;
  /// One backbone output for `instruction`, stamped `stamp_ns`: VL features of `frame` (the newest
  /// rendered one; none before the first) and the words (GR00T, `vl` sizes them), or every layer of one
  /// prefix observation (π0.5). Write errors are the next sample's to fix.
  void publish_backbone(const BackboneConfig& vl, const RgbdFrame& frame, const std::string& instruction,
                        std::uint64_t episode_id, std::int64_t stamp_ns);
  dds::Reader<msgs::Grounding> grounding_rd;
  std::unique_ptr<msgs::Grounding> grounding = std::make_unique<msgs::Grounding>();

  // What the stand-in VLM server answers from (its thread, and the episode loop's): this episode's
  // frames and bodies. Declared before the server, so that it outlives the server's thread.
  struct Oracle {
    std::mutex mu;
    std::deque<StoredFrame> frames;
    bool active = false;
    EpisodeSpec spec;
    int target_idx = -1, place_idx = -1;
    std::mt19937_64 rng{7};
  } oracle;
  VlmBridgeProcess bridge;
  std::unique_ptr<VlmServer> vlm_server;

 private:
  bool answer(const VlmRequestSeen& req, double coord_scale, std::string* content, std::string* error);

  SessionOptions opt_;
  vlm::ReplyFormat vlm_format_ = vlm::ReplyFormat::kQwen3Vl;
  VlmServerConfig vlm_cfg_;
};

}  // namespace pointact::rig
