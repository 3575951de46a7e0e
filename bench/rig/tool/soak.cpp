// pointact-rig soak: pointactd and pointact-vlm against the rig at its full rates for minutes or hours,
// with a fault injected every few seconds (peers restarting, camera and state gaps, malformed and failed
// VLM answers, stale features, clock jumps). It accounts for every chunk, samples pointactd's resident
// memory, collects tick p99 and every hold with its reasons, and with --check fails on a lost chunk, a
// hold without a reason, memory growth beyond the bound, a fault that did not land or that pointactd did
// not recover from, or a pointactd that died.
#include <signal.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <functional>
#include <limits>
#include <map>
#include <memory>
#include <mutex>
#include <string>
#include <thread>
#include <vector>

#include "demo_types.h"
#include "pointact/arm/arm_loop.h"
#include "pointact/core/cli.h"
#include "pointact/core/clock.h"
#include "pointact/core/durable_file.h"
#include "pointact/core/json_writer.h"
#include "pointact/core/percentile.h"
#include "pointact/msgs/msgs.h"
#include "pointact/pipeline/tick_types.h"
#include "pointact/rig/backbone_sim.h"
#include "rig_session.h"
#include "rig_tool.h"

namespace pointact::rig {

namespace {

using msgs::bit;
using msgs::Reason;

enum class Fault {
  kVlmBadReply,
  kCameraGap,
  kBridgeRestart,
  kStaleFeatures,
  kVlmHttpErrors,
  kClockJumpForward,
  kArmRestart,
  kStateGap,
  kClockJumpBack,
  kVlmWrongSize,
};

struct FaultSpec {
  Fault fault;
  const char* name;
  double duration_s;  ///< how long the fault lasts (0: an event)
  /// The VLM faults start a new episode: pointactd asks the VLM only when it needs a grounding, so a
  /// faulty answer is queued at the server and the new instruction makes pointactd ask for it.
  bool new_episode;
  /// The fault has landed when pointactd names one of these before the next fault (0: other evidence).
  std::uint32_t expect_reasons;
  /// What the fault can make pointactd name: it has recovered once none of these is named for
  /// kRecoveredFor_s. Only its own reasons, so that a loaded machine's unrelated state_stale blips (the rig
  /// late with a 100 Hz sample) are not taken for a fault pointactd never got over.
  std::uint32_t own_reasons;
  const char* what;
};

constexpr std::uint32_t kGroundingReasons = bit(Reason::kGroundingMissing) | bit(Reason::kGroundingOtherEpisode) |
                                            bit(Reason::kGroundingMalformed) | bit(Reason::kGroundingOutsideImage) |
                                            bit(Reason::kGroundingNoDepth) | bit(Reason::kGroundingNoFrame) |
                                            bit(Reason::kGroundingStale) | bit(Reason::kFeaturesOtherEpisode);
constexpr std::uint32_t kClockReasons = bit(Reason::kStateStale) | bit(Reason::kStateInvalid) |
                                        bit(Reason::kFeaturesStale) | bit(Reason::kFeaturesInvalid) |
                                        bit(Reason::kDepthStale) | bit(Reason::kGroundingStale) |
                                        bit(Reason::kGroundingNoFrame);

// In the order they are injected, round robin.
constexpr FaultSpec kFaults[] = {
    {Fault::kVlmBadReply, "vlm_bad_reply", 0, true, bit(Reason::kGroundingMalformed), kGroundingReasons,
     "a new episode, and the VLM's first answer is a malformed point reply"},
    {Fault::kCameraGap, "camera_gap", 1.5, false, bit(Reason::kDepthStale),
     bit(Reason::kDepthStale) | bit(Reason::kGroundingNoFrame) | bit(Reason::kGroundingNoDepth),
     "no camera frames for 1.5 s (longer on a slow machine: outlasts two ticks)"},
    {Fault::kBridgeRestart, "bridge_restart", 0, false, 0, kGroundingReasons,
     "pointact-vlm stopped (SIGTERM) and a new one started at once"},
    {Fault::kStaleFeatures, "stale_features", 1.5, false, bit(Reason::kFeaturesStale), bit(Reason::kFeaturesStale),
     "VL features stamped 2 s in the past, for 1.5 s (or two ticks)"},
    {Fault::kVlmHttpErrors, "vlm_http_errors", 0, true, 0, kGroundingReasons,
     "a new episode, and the VLM answers 500, then a truncated body, then resets the connection"},
    {Fault::kClockJumpForward, "clock_jump_forward", 1.0, false,
     bit(Reason::kStateStale) | bit(Reason::kStateInvalid) | bit(Reason::kFeaturesStale) |
         bit(Reason::kFeaturesInvalid),
     kClockReasons, "every rig stamp 5 s ahead for 1 s or two ticks (a peer's clock stepped)"},
    {Fault::kArmRestart, "arm_restart", 0, false, 0, 0,
     "the arm-side executor destroyed and created again (its DDS endpoints too)"},
    {Fault::kStateGap, "state_gap", 0.5, false, bit(Reason::kStateStale), bit(Reason::kStateStale),
     "no robot state for 0.5 s (or two ticks)"},
    {Fault::kClockJumpBack, "clock_jump_back", 1.0, false, bit(Reason::kStateStale) | bit(Reason::kFeaturesStale),
     kClockReasons, "every rig stamp 5 s behind for 1 s (or two ticks)"},
    // No expected reason: coordinates 2.56x too large are refused only when they leave the image; inside
    // it they are a wrong point no runtime check can tell from a right one (the report says which).
    {Fault::kVlmWrongSize, "vlm_wrong_size", 0, true, 0, kGroundingReasons,
     "a new episode; the VLM answers in pixels of a 2.56x larger image, then with a body that is no completion"},
};
constexpr int kNumFaults = static_cast<int>(sizeof kFaults / sizeof kFaults[0]);

// Holds for these reasons are the safety envelope refusing the head's output (the rig's head has random
// weights, so its chunks leave the workspace now and then), not an input fault: pointactd's inputs are
// fine once health names nothing else.
constexpr std::uint32_t kPolicyReasons =
    bit(Reason::kOutsideWorkspace) | bit(Reason::kStepLimit) | bit(Reason::kGripperRange);
// Recovered: health named none of the fault's own reasons for this long without a break.
constexpr double kRecoveredFor_s = 0.5;
// A fault is not injected while pointactd has not yet recovered from the previous one: its slot is skipped,
// at most this many in a row, so a loaded machine gives each recovery more time instead of piling faults
// on a pointactd still recovering (which the check would then call "not recovered").
constexpr int kMaxSkippedSlots = 2;

struct Task {
  const char* instruction;
  const char* target;
  const char* placement;
};
constexpr Task kTasks[] = {{"put the red cube on the plate", "red cube", "plate"},
                           {"put the blue cylinder in the tray", "blue cylinder", "tray"},
                           {"put the green box in the tray", "green box", "tray"}};

struct SoakOptions {
  SessionOptions session;
  double duration_s = 120;
  double fault_every_s = 5;
  double episode_s = 20;         ///< the longest episode (VLM faults start one earlier)
  double warmup_s = 30;          ///< resident memory is measured from here (start-up, discovery, first episode)
  double rss_growth_kib = 2048;  ///< --check: allowed growth of pointactd's resident memory after warm-up
  bool check = false;
};

struct FaultEvent {
  int kind = 0;
  double start_s = 0, end_s = 0;
  double recovered_s = -1;  ///< from the fault's end to kRecoveredFor_s free of its reasons (−1: not before the next)
  bool landed = false;
  std::string evidence;  ///< what showed it landed, or what was missing
};

struct Hold {
  double start_s = 0, end_s = -1;
  std::uint32_t reasons = 0;
  std::uint8_t worst_state = 0;
  std::string cause;
};

struct HealthSample {
  double t_s;
  std::uint32_t reasons;
};

// From a fault's end (end_s) to the start of the first kRecoveredFor_s of health naming none of its own
// reasons, among the samples in (end_s, limit_s]; −1 if there is none. 0 for a fault with no own reasons.
double recovery_s(const std::vector<HealthSample>& health, double end_s, double limit_s, std::uint32_t own) {
  if (own == 0) return 0;
  double run_start = -1;
  for (const HealthSample& h : health) {
    if (h.t_s <= end_s) continue;
    if (h.t_s > limit_s) break;
    if ((h.reasons & own) != 0) {
      run_start = -1;
    } else if (run_start < 0) {
      run_start = h.t_s;
    }
    if (run_start >= 0 && h.t_s - run_start >= kRecoveredFor_s) return run_start - end_s;
  }
  return -1;
}

// What pointactd said, taken by its own thread with monitor readers (they keep 256 samples), so that a
// main loop busy rendering or a thread starved on a loaded machine loses nothing.
struct Observer {
  std::mutex mu;
  std::uint64_t received = 0, motion = 0;
  bool seq_increasing = true;
  std::uint64_t last_seq = 0;
  struct SeqAnomaly {
    double t_s;
    std::uint64_t after, seq;
  };
  std::vector<SeqAnomaly> seq_anomalies;  ///< the first ten chunks whose seq did not increase
  std::vector<double> motion_s;           ///< receive time of every motion chunk
  msgs::Health last_health{};
  bool have_health = false;
  std::uint64_t health_samples = 0, holds_without_reason = 0;
  std::vector<HealthSample> health;  ///< every health sample's time and reasons
  std::vector<Hold> holds;
  bool hold_open = false;
  std::map<int, std::uint64_t> reason_samples;  ///< non-ok health samples naming each reason bit
  std::vector<std::uint32_t> tick_p99_us;
  std::function<void(const msgs::ActionChunk&)> on_chunk;  ///< called with each chunk (not under mu)
  dds::Reader<msgs::ActionChunk> chunk_rd;
  dds::Reader<msgs::Health> health_rd;

  Status create(dds_entity_t participant) {
    POINTACT_RETURN_IF_ERROR(chunk_rd.create_monitor(participant, 256));
    return health_rd.create_monitor(participant, 256);
  }

  void run(std::int64_t t0_ns, const std::atomic<bool>* stop) {
    auto chunk = std::make_unique<msgs::ActionChunk>();
    msgs::Health h{};
    while (!stop->load()) {
      const double t = static_cast<double>(core::monotonic_ns() - t0_ns) / 1e9;
      while (chunk_rd.take(chunk.get())) {
        if (on_chunk) on_chunk(*chunk);
        std::lock_guard<std::mutex> lock(mu);
        ++received;
        if (chunk->seq <= last_seq) {
          seq_increasing = false;
          if (seq_anomalies.size() < 10) seq_anomalies.push_back({t, last_seq, chunk->seq});
        }
        last_seq = chunk->seq;
        if (chunk->kind == static_cast<std::uint8_t>(msgs::ChunkKind::kMotion)) ++motion, motion_s.push_back(t);
      }
      while (health_rd.take(&h)) {
        std::lock_guard<std::mutex> lock(mu);
        on_health(h, t);
      }
      std::this_thread::sleep_for(std::chrono::milliseconds(1));
    }
  }

  void on_health(const msgs::Health& h, double t) {
    last_health = h;
    have_health = true;
    ++health_samples;
    tick_p99_us.push_back(h.tick_latency_p99_us);
    health.push_back({t, h.reasons});
    if (h.state != 0) {
      for (int b = 0; b < msgs::kNumReasons; ++b) {
        if ((h.reasons & (1u << b)) != 0) ++reason_samples[b];
      }
    }
    const bool holding = h.state >= 2;  // STATE_HOLDING or STATE_FAULT
    if (holding && h.reasons == 0) ++holds_without_reason;
    if (holding && !hold_open) holds.push_back({t, -1, 0, 0, ""}), hold_open = true;
    if (holding) {
      holds.back().reasons |= h.reasons;
      holds.back().worst_state = std::max(holds.back().worst_state, h.state);
    } else if (hold_open) {
      holds.back().end_s = t;
      hold_open = false;
    }
  }
};

std::string reasons_text(std::uint32_t reasons) {
  char b[512];
  pipeline::reasons_to_text(reasons, b, sizeof b);
  return b[0] != '\0' ? b : "(none)";
}

// pointactd's resident set (KiB) from /proc, −1 if it cannot be read.
long long rss_kib(pid_t pid) {
  std::ifstream f("/proc/" + std::to_string(pid) + "/status");
  for (std::string line; std::getline(f, line);) {
    if (line.rfind("VmRSS:", 0) == 0) return std::atoll(line.c_str() + 6);
  }
  return -1;
}

// SIGINT / SIGTERM end the soak early; it still stops its children and reports (exit 1).
std::atomic<bool> g_interrupted{false};
void on_signal(int) { g_interrupted.store(true); }

class Soak {
 public:
  explicit Soak(SoakOptions o) : opt_(std::move(o)) {}
  int run();

 private:
  void start_episode(double t);
  bool inject(int kind, double t, std::string* error);
  bool last_fault_recovered();
  double fault_duration_s(const FaultSpec& f, double t);
  int skipped_slots_ = 0;
  void settle_fault();
  bool restart_arm(std::string* error);
  void stop_arm();
  int report(double duration_s, const std::string& aborted, const std::string& died_log);

  SoakOptions opt_;
  RigSession s_;
  std::int64_t t0_ns_ = 0;
  double end_s_ = 0;  ///< when the observer stopped (after the quiet end)
  // The arm: one simulated arm for the whole soak (reset at each episode) and its executor's loop.
  ArmSim arm_{ArmConfig{}, Eigen::Vector3d(0.45, 0.0, 0.30)};
  SharedArm shared_;
  std::unique_ptr<arm::ArmLoop> arm_loop_;
  std::atomic<bool> arm_stop_{false};
  std::thread arm_thread_;
  int arm_loop_fault_ = -1;  ///< the arm_restart fault that created the running loop (−1: the first loop)
  std::uint64_t arm_accepted_ = 0, arm_refused_ = 0, arm_stops_ = 0, arm_restarts_ = 0;
  // The episode.
  EpisodeSpec spec_;
  Scene scene_;
  std::uint64_t episode_id_ = 1000;
  int task_ = -1;
  double episode_end_s_ = -1;
  std::atomic<std::uint64_t> current_episode_{0};
  std::vector<double> episode_starts_s_;
  // Fault state the main loop applies to what it publishes.
  double camera_off_until_s_ = -1, stale_features_until_s_ = -1;
  // Read by the state thread too. skew_ns_ is written before skew_until_s_ (release), read after it.
  std::atomic<double> state_off_until_s_{-1}, skew_until_s_{-1};
  std::atomic<std::int64_t> skew_ns_{0};
  std::vector<FaultEvent> faults_;
  std::vector<std::pair<double, long long>> rss_kib_;  ///< (s, KiB) once a second
  Observer obs_;
};

bool Soak::restart_arm(std::string* error) {
  stop_arm();
  const Status st = arm::ArmLoop::create(rig_executor_config(), s_.pp.handle(), 10, &arm_loop_);
  if (!st.is_ok()) {
    *error = st.message();
    return false;
  }
  arm_stop_ = false;
  arm_thread_ = std::thread([this] { arm_loop_->run(&arm_stop_, shared_.io()); });
  return true;
}

void Soak::stop_arm() {
  if (!arm_loop_) return;
  arm_stop_ = true;
  arm_thread_.join();
  const arm::ExecutorStats& es = arm_loop_->executor().stats();
  arm_accepted_ += es.motion_accepted;
  arm_refused_ += es.refused;
  arm_stops_ += es.stops;
  // The loop a restart created must have taken chunks: the restart landed only then.
  if (arm_loop_fault_ >= 0) {
    FaultEvent& f = faults_[static_cast<std::size_t>(arm_loop_fault_)];
    if (es.motion_accepted + es.refused == 0) {
      f.landed = false;
      f.evidence += "; the new executor took no chunk";
    } else {
      f.evidence += "; the new executor took " + std::to_string(es.motion_accepted + es.refused) + " chunks";
    }
  }
  arm_loop_.reset();
}

void Soak::start_episode(double t) {
  task_ = (task_ + 1) % 3;
  const int n = static_cast<int>(episode_starts_s_.size());
  spec_ = EpisodeSpec{};
  spec_.name = std::string("soak ") + kTasks[task_].instruction;
  spec_.instruction = kTasks[task_].instruction;
  spec_.target = kTasks[task_].target;
  spec_.placement = kTasks[task_].placement;
  spec_.objects_shift_m = Eigen::Vector2d(0.02 * ((n % 5) - 2), 0.015 * ((n % 3) - 1));
  spec_.mode = ArmMode::kServoToTarget;
  spec_.vlm.latency_s = 0.2;
  scene_ = make_tabletop_scene(spec_.objects_shift_m);
  {
    std::lock_guard<std::mutex> lock(shared_.mu);
    arm_.reset(Eigen::Vector3d(0.42 + 0.01 * (n % 4), -0.03 + 0.02 * (n % 3), 0.30));
  }
  s_.begin_episode(spec_, scene_.find(spec_.target), scene_.find(spec_.placement));
  ++episode_id_;
  current_episode_ = episode_id_;
  msgs::Instruction ins{};
  ins.stamp_ns = core::now_ns();
  ins.episode_id = episode_id_;
  ins.text_length = msgs::set_text(ins.text, sizeof ins.text, spec_.instruction.c_str());
  (void)s_.peer.instruction.write(ins);
  episode_starts_s_.push_back(t);
  episode_end_s_ = t + opt_.episode_s;
}

// A timed fault must outlast a tick, or it can fall between two ticks' input checks and pointactd never
// sees it: on a slow machine (CI measured 0.58 s tick p99 with the head) a 0.5 s state gap did. So the
// spec's duration is stretched to twice the worst tick p99 pointactd reported in the last 10 s (recent,
// so that one slow start-up tick does not stretch every fault), plus 0.2 s for the staleness limits; the
// report gives every fault's actual span.
double Soak::fault_duration_s(const FaultSpec& f, double t) {
  if (f.duration_s <= 0) return 0;
  std::uint32_t worst_us = 0;
  {
    std::lock_guard<std::mutex> lock(obs_.mu);
    for (std::size_t i = obs_.health.size(); i-- > 0 && obs_.health[i].t_s >= t - 10;) {
      worst_us = std::max(worst_us, obs_.tick_p99_us[i]);
    }
  }
  // Never past most of the interval: faults must not overlap.
  const double stretched = std::min(2.0 * static_cast<double>(worst_us) / 1e6 + 0.2, 0.8 * opt_.fault_every_s);
  return std::max(f.duration_s, stretched);
}

// report()'s recovery rule, applied live: the skip decision and the verdict cannot disagree.
bool Soak::last_fault_recovered() {
  if (faults_.empty()) return true;
  const FaultEvent& f = faults_.back();
  std::lock_guard<std::mutex> lock(obs_.mu);
  return recovery_s(obs_.health, f.end_s, std::numeric_limits<double>::infinity(), kFaults[f.kind].own_reasons) >= 0;
}

bool Soak::inject(int kind, double t, std::string* error) {
  const FaultSpec& spec = kFaults[kind];
  FaultSpec f = spec;
  f.duration_s = fault_duration_s(spec, t);
  faults_.push_back({kind, t, t + f.duration_s, -1, false, ""});
  switch (f.fault) {
    case Fault::kVlmBadReply:
      s_.vlm_server->push_fault(VlmFault::kBadReply);
      break;
    case Fault::kCameraGap:
      camera_off_until_s_ = t + f.duration_s;
      break;
    case Fault::kBridgeRestart:
      if (!s_.bridge.restart(error)) return false;
      break;
    case Fault::kStaleFeatures:
      stale_features_until_s_ = t + f.duration_s;
      break;
    case Fault::kVlmHttpErrors:
      s_.vlm_server->push_fault(VlmFault::kHttp500);
      s_.vlm_server->push_fault(VlmFault::kTruncatedBody);
      s_.vlm_server->push_fault(VlmFault::kReset);
      break;
    case Fault::kClockJumpForward:
    case Fault::kClockJumpBack:
      skew_ns_.store((f.fault == Fault::kClockJumpForward ? 5 : -5) * 1'000'000'000LL);
      skew_until_s_.store(t + f.duration_s, std::memory_order_release);
      break;
    case Fault::kArmRestart:
      ++arm_restarts_;
      if (!restart_arm(error)) return false;
      arm_loop_fault_ = static_cast<int>(faults_.size()) - 1;
      break;
    case Fault::kStateGap:
      state_off_until_s_ = t + f.duration_s;
      break;
    case Fault::kVlmWrongSize:
      s_.vlm_server->push_fault(VlmFault::kWrongSize);
      s_.vlm_server->push_fault(VlmFault::kMalformedBody);
      break;
  }
  if (f.new_episode) start_episode(t);
  return true;
}

// Just before the next fault (or at the end): the evidence only the main loop can see that the last
// fault landed. Reasons pointactd named are checked in report().
void Soak::settle_fault() {
  if (faults_.empty()) return;
  FaultEvent& f = faults_.back();
  switch (kFaults[f.kind].fault) {
    case Fault::kVlmBadReply:
    case Fault::kVlmHttpErrors:
    case Fault::kVlmWrongSize: {
      const int pending = s_.vlm_server->pending_faults();
      f.landed = pending == 0;
      f.evidence = pending == 0 ? "the server answered with every queued fault"
                                : std::to_string(pending) + " queued server faults never asked for";
      break;
    }
    case Fault::kBridgeRestart: {
      s_.bridge.reap();
      const bool old_gone = s_.bridge.exiting_pid <= 0;
      const bool new_matched = s_.grounding_rd.matched_writers() > 0;
      f.landed = old_gone && new_matched;
      f.evidence = std::string(old_gone ? "the old pointact-vlm exited" : "the old pointact-vlm is still running") +
                   (new_matched ? ", the new one's grounding writer matched" : ", the new one never matched");
      break;
    }
    case Fault::kArmRestart: {
      const bool matched = arm_loop_ && arm_loop_->matched_writers() > 0;
      f.landed = matched;  // and, once it stops, it must have taken chunks (stop_arm)
      f.evidence = matched ? "the new executor matched pointactd's chunk writer" : "the new executor never matched";
      break;
    }
    default:
      f.landed = true;  // decided by the reasons pointactd named (report)
      break;
  }
}

int Soak::run() {
  std::printf(
      "pointact soak: pointactd and pointact-vlm against the rig on loopback DDS domain %d for %.0f s, a fault "
      "every %.1f s (%d kinds, round robin), episodes of at most %.0f s\n",
      opt_.session.domain, opt_.duration_s, opt_.fault_every_s, kNumFaults, opt_.episode_s);
  struct sigaction sa {};
  sa.sa_handler = on_signal;
  sigaction(SIGINT, &sa, nullptr);
  sigaction(SIGTERM, &sa, nullptr);
  if (!s_.start(opt_.session, "pointact-rig soak")) return 1;
  std::printf("camera: %s; pointactd pid %d\n", s_.renderer->description().c_str(), static_cast<int>(s_.pointactd.pid));
  shared_.arm = &arm_;
  shared_.print_events = false;
  // The arm servoes to the target point of pointactd's chunks (a scripted expert, as in the demo's
  // grasp episodes): the head's weights are random, and an arm following them would leave the
  // workspace within seconds and hold there. The executor still takes every chunk and computes its
  // setpoints from the measured pose; the simulated arm does not apply them.
  arm_.set_mode(ArmMode::kServoToTarget);
  obs_.on_chunk = [this](const msgs::ActionChunk& c) {
    if (c.episode_id != current_episode_.load()) return;
    std::lock_guard<std::mutex> lock(shared_.mu);
    arm_.on_chunk(c);
  };
  std::string err;
  const Status created = obs_.create(s_.pp.handle());
  if (!created.is_ok()) {
    std::fprintf(stderr, "pointact-rig soak: %s\n", created.message());
    return 1;
  }
  for (int i = 0; i < 200 && (obs_.chunk_rd.matched_writers() == 0 || obs_.health_rd.matched_writers() == 0); ++i) {
    std::this_thread::sleep_for(std::chrono::milliseconds(50));
  }
  if (obs_.chunk_rd.matched_writers() == 0 || obs_.health_rd.matched_writers() == 0) {
    std::fprintf(stderr, "pointact-rig soak: the observer's readers did not match pointactd's writers in 10 s\n");
    return 1;
  }
  if (!restart_arm(&err)) {
    std::fprintf(stderr, "pointact-rig soak: %s\n", err.c_str());
    return 1;
  }
  t0_ns_ = core::monotonic_ns();
  std::atomic<bool> obs_stop{false}, state_stop{false};
  std::thread obs_thread([&] { obs_.run(t0_ns_, &obs_stop); });
  // The arm's state at 100 Hz from its own thread, as a real arm publishes it: from the main loop, a
  // slow render (llvmpipe under ASan on a loaded 2-core machine) delayed it past pointactd's 100 ms limit,
  // and the state_stale holds that followed hid the faults' own.
  std::thread state_thread([&] {
    auto next = std::chrono::steady_clock::now();
    while (!state_stop.load()) {
      const double ts = static_cast<double>(core::monotonic_ns() - t0_ns_) / 1e9;
      if (ts >= state_off_until_s_.load()) {
        msgs::RobotState st{};
        {
          std::lock_guard<std::mutex> lock(shared_.mu);
          arm_.fill_state(&st);
        }
        const bool skewed = ts < skew_until_s_.load(std::memory_order_acquire);
        st.stamp_ns = core::now_ns() + (skewed ? skew_ns_.load() : 0);
        (void)s_.peer.state.write(st);
      }
      next += std::chrono::milliseconds(10);
      const auto now = std::chrono::steady_clock::now();
      if (next < now) next = now;  // late: no burst to catch up
      std::this_thread::sleep_until(next);
    }
  });

  BackboneConfig bb;
  bb.width = opt_.session.vl_width;
  RgbdFrame frame;
  int next_fault = 0, skipped_in_row = 0;
  // The first fault half-way between two episode starts' 5 s steps: with the default rates a fault never
  // falls on a timed episode start (at multiples of 20 s), so their holds are told apart.
  double next_fault_s = 7.5, last_features_s = -1, last_render_s = -1, last_rss_s = -1, last_step_s = 0,
         last_progress_s = 0;
  std::string aborted, died_log;
  double t = 0;
  for (;;) {
    t = static_cast<double>(core::monotonic_ns() - t0_ns_) / 1e9;
    if (t >= opt_.duration_s) break;
    if (g_interrupted.load()) {
      aborted = "interrupted by a signal";
      break;
    }
    if (t >= episode_end_s_) start_episode(t);
    if (t >= next_fault_s) {
      if (!last_fault_recovered() && skipped_in_row < kMaxSkippedSlots) {
        ++skipped_in_row;
        ++skipped_slots_;
      } else {
        skipped_in_row = 0;
        settle_fault();
        if (!inject(next_fault, t, &err)) {
          aborted = std::string("fault ") + kFaults[next_fault].name + ": " + err;
          break;
        }
        next_fault = (next_fault + 1) % kNumFaults;
      }
      next_fault_s += opt_.fault_every_s;
      if (next_fault_s < t) next_fault_s = t + opt_.fault_every_s;  // a stalled loop does not fire a burst
    }
    s_.bridge.reap();
    {
      std::lock_guard<std::mutex> lock(shared_.mu);
      arm_.step(t, t - last_step_s, &scene_);
    }
    last_step_s = t;
    const std::int64_t stamp =
        core::now_ns() + (t < skew_until_s_.load(std::memory_order_acquire) ? skew_ns_.load() : 0);
    if (t - last_features_s >= 0.1) {
      const std::int64_t fs = t < stale_features_until_s_ ? stamp - 2'000'000'000LL : stamp;
      s_.publish_backbone(bb, frame, spec_.instruction, episode_id_, fs);
      last_features_s = t;
    }
    if (t - last_render_s >= 1.0 / 15 && t >= camera_off_until_s_) {
      if (!s_.renderer->render(scene_, &frame, &err)) {
        aborted = "render: " + err;
        break;
      }
      s_.cam.publish(frame, scene_.color, stamp);
      s_.remember_frame({stamp, frame.mask, frame.rgb, scene_});
      last_render_s = t;
    }
    while (s_.grounding_rd.take(s_.grounding.get())) {
    }
    if (t - last_rss_s >= 1.0) {
      int status = 0;
      if (s_.pointactd.exited(&status)) {
        died_log = read_log(opt_.session.out + "/pointactd.log");
        aborted = "pointactd exited (wait status " + std::to_string(status) + ")";
        break;
      }
      rss_kib_.emplace_back(t, rss_kib(s_.pointactd.pid));
      last_rss_s = t;
    }
    if (t - last_progress_s >= 30) {
      std::lock_guard<std::mutex> lock(obs_.mu);
      std::printf("[%3d:%02d] chunks received %llu (%llu motion), faults %zu, holds %zu, pointactd %.1f MiB\n",
                  static_cast<int>(t) / 60, static_cast<int>(t) % 60, static_cast<unsigned long long>(obs_.received),
                  static_cast<unsigned long long>(obs_.motion), faults_.size(), obs_.holds.size(),
                  static_cast<double>(rss_kib_.back().second) / 1024);
      std::fflush(stdout);
      last_progress_s = t;
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(2));
  }
  state_stop = true;
  state_thread.join();
  settle_fault();
  // The end: inputs stop, so pointactd holds once and then publishes nothing; after a quiet second its
  // count of chunks written is final and must equal what arrived.
  s_.end_episode();
  std::this_thread::sleep_for(std::chrono::milliseconds(1500));
  obs_stop = true;
  obs_thread.join();
  end_s_ = static_cast<double>(core::monotonic_ns() - t0_ns_) / 1e9;
  stop_arm();
  s_.stop();
  return report(t, aborted, died_log);
}

int Soak::report(double duration_s, const std::string& aborted, const std::string& died_log) {
  std::lock_guard<std::mutex> lock(obs_.mu);
  if (obs_.hold_open) obs_.holds.back().end_s = end_s_;
  // A hold's cause: the most recent event at or before its start (a fault, whose window is its duration
  // plus 2 s to recover, or an episode's start, 3 s: no grounding yet), else unexplained; a hold for the
  // head's output alone is policy_output. A heuristic: the reasons are the facts.
  std::map<std::string, std::pair<int, double>> by_cause;  // cause -> (holds, seconds)
  std::map<std::string, std::uint32_t> cause_reasons;
  for (Hold& h : obs_.holds) {
    double latest = h.start_s >= duration_s ? 1e300 : -1;  // the end: inputs stop on purpose
    h.cause = h.start_s >= duration_s ? "end_of_run" : "unexplained";
    for (const FaultEvent& f : faults_) {
      if (h.start_s >= f.start_s && h.start_s <= f.end_s + 2.0 && f.start_s > latest) {
        h.cause = kFaults[f.kind].name;
        latest = f.start_s;
      }
    }
    for (double e : episode_starts_s_) {
      if (h.start_s >= e && h.start_s <= e + 3.0 && e > latest) h.cause = "episode_start", latest = e;
    }
    if (h.reasons != 0 && (h.reasons & ~kPolicyReasons) == 0) h.cause = "policy_output";
    by_cause[h.cause].first += 1;
    by_cause[h.cause].second += h.end_s - h.start_s;
    cause_reasons[h.cause] |= h.reasons;
  }
  // Each fault, within its own window (to the next fault): it landed (pointactd named an expected reason,
  // or the evidence settle_fault found), and pointactd recovered (kRecoveredFor_s of health naming none of
  // the fault's own reasons, after the fault's end).
  int unrecovered = 0, not_landed = 0;
  double worst_recovery_s = 0;
  for (std::size_t i = 0; i < faults_.size(); ++i) {
    FaultEvent& f = faults_[i];
    const FaultSpec& spec = kFaults[f.kind];
    const bool last = i + 1 == faults_.size();
    const double limit = last ? duration_s : faults_[i + 1].start_s;
    if (spec.expect_reasons != 0) {
      std::uint32_t seen = 0;
      for (const HealthSample& h : obs_.health) {
        if (h.t_s >= f.start_s && h.t_s <= limit) seen |= h.reasons & spec.expect_reasons;
      }
      const bool named = seen != 0;
      f.landed = f.landed && named;
      f.evidence +=
          (f.evidence.empty() ? "" : "; ") + (named ? "pointactd named " + reasons_text(seen)
                                                    : "pointactd never named " + reasons_text(spec.expect_reasons));
    }
    if (f.kind == static_cast<int>(Fault::kVlmWrongSize)) {
      std::uint32_t seen = 0;
      for (const HealthSample& h : obs_.health) {
        if (h.t_s >= f.start_s && h.t_s <= limit) seen |= h.reasons;
      }
      f.evidence += (seen & bit(Reason::kGroundingOutsideImage)) != 0
                        ? "; pointactd refused the point (grounding_outside_image)"
                        : "; the scaled point stayed inside the image and was taken (a wrong point, as a VLM's mistake "
                          "would be)";
    }
    f.recovered_s = recovery_s(obs_.health, f.end_s, limit, spec.own_reasons);
    // A fault at the very end, or one cut short by an abort, has had no time to show either.
    const bool judged = !last || (aborted.empty() && limit - f.end_s >= 3.0);
    if (!judged) continue;
    if (!f.landed) ++not_landed;
    if (f.recovered_s < 0) {
      ++unrecovered;
    } else {
      worst_recovery_s = std::max(worst_recovery_s, f.recovered_s);
    }
  }
  const std::uint64_t published = obs_.have_health ? obs_.last_health.chunks_published : 0;
  const long long lost = static_cast<long long>(published) - static_cast<long long>(obs_.received);
  // Growth: the peak of the last window against the peak of the first window after warm-up (peaks,
  // because the allocator returns and takes pages as DDS buffers come and go).
  const double warm_s = std::min(opt_.warmup_s, duration_s / 4);
  const double window_s = std::clamp((duration_s - warm_s) / 4, 1.0, 30.0);
  long long rss_base = -1, rss_end = -1, rss_max = -1;
  for (const auto& [ts, kib] : rss_kib_) {
    if (kib < 0) continue;
    if (ts >= warm_s && ts <= warm_s + window_s) rss_base = std::max(rss_base, kib);
    if (ts >= duration_s - window_s) rss_end = std::max(rss_end, kib);
    rss_max = std::max(rss_max, kib);
  }
  const bool rss_measured = rss_base >= 0 && rss_end >= 0;
  const long long growth_kib = rss_measured ? rss_end - rss_base : 0;
  std::vector<std::uint32_t> p99 = obs_.tick_p99_us;
  const std::uint32_t p99_max = p99.empty() ? 0 : *std::max_element(p99.begin(), p99.end());
  const std::uint32_t p99_med = core::percentile_in_place(p99.data(), p99.size(), 50);

  if (!aborted.empty()) std::printf("\nABORTED at %.1f s: %s\n", duration_s, aborted.c_str());
  std::printf("\n== soak: %.0f s, %zu faults, %zu episodes\n", duration_s, faults_.size(), episode_starts_s_.size());
  std::printf("chunks: written by pointactd %llu, received %llu, lost %lld; %llu with motion; seq %s\n",
              static_cast<unsigned long long>(published), static_cast<unsigned long long>(obs_.received), lost,
              static_cast<unsigned long long>(obs_.motion), obs_.seq_increasing ? "increasing" : "NOT increasing");
  for (const Observer::SeqAnomaly& a : obs_.seq_anomalies) {
    std::printf("  chunk seq %llu after %llu at %.2f s\n", static_cast<unsigned long long>(a.seq),
                static_cast<unsigned long long>(a.after), a.t_s);
  }
  std::printf(
      "pointactd resident memory (peaks of %.0f s windows): %.2f MiB after warm-up (%.0f s), %.2f MiB at the end, "
      "max %.2f MiB: growth %+lld KiB (bound %.0f KiB)\n",
      window_s, static_cast<double>(rss_base) / 1024, warm_s, static_cast<double>(rss_end) / 1024,
      static_cast<double>(rss_max) / 1024, growth_kib, opt_.rss_growth_kib);
  std::printf("tick p99 (pointactd's health, %llu samples): median %u us, max %u us; pointactd CPU %.1f s\n",
              static_cast<unsigned long long>(obs_.health_samples), p99_med, p99_max, s_.pointactd.cpu_s);
  std::printf(
      "arm-side executor: %llu chunks followed, %llu refused, %llu stops, %llu restarts (the simulated arm follows "
      "the scripted servo, not these setpoints)\n",
      static_cast<unsigned long long>(arm_accepted_), static_cast<unsigned long long>(arm_refused_),
      static_cast<unsigned long long>(arm_stops_), static_cast<unsigned long long>(arm_restarts_));
  std::printf(
      "faults: %d did not land, %d not recovered from (%.1f s of health naming none of the fault's reasons) "
      "before the next; slowest recovery %.2f s\n",
      not_landed, unrecovered, kRecoveredFor_s, worst_recovery_s);
  int stretched = 0;
  double longest_s = 0;
  for (const FaultEvent& f : faults_) {
    if (f.end_s - f.start_s > kFaults[f.kind].duration_s + 1e-9) ++stretched;
    longest_s = std::max(longest_s, f.end_s - f.start_s);
  }
  if (skipped_slots_ != 0) {
    std::printf(
        "  %d fault slots skipped: pointactd was still recovering from the fault before (at most %d in a row)\n",
        skipped_slots_, kMaxSkippedSlots);
  }
  if (stretched != 0) {
    std::printf("  %d timed faults lasted longer than their kind's span, to outlast two ticks (longest %.2f s)\n",
                stretched, longest_s);
  }
  for (const FaultEvent& f : faults_) {
    if (!f.landed || f.recovered_s < 0) {
      std::printf("  %-18s at %7.2f s: %s, %s; %s\n", kFaults[f.kind].name, f.start_s,
                  f.landed ? "landed" : "DID NOT LAND", f.recovered_s >= 0 ? "recovered" : "NOT RECOVERED",
                  f.evidence.c_str());
    }
  }
  std::printf("holds: %zu, %llu health samples holding without a reason\n", obs_.holds.size(),
              static_cast<unsigned long long>(obs_.holds_without_reason));
  for (const auto& [cause, n] : by_cause) {
    std::printf("  %-20s %4d holds, %6.1f s in all; reasons %s\n", cause.c_str(), n.first, n.second,
                reasons_text(cause_reasons[cause]).c_str());
  }
  if (obs_.holds.size() <= 40) {
    for (const Hold& h : obs_.holds) {
      std::printf("  hold at %7.2f s for %5.2f s: %-18s %s\n", h.start_s, h.end_s - h.start_s, h.cause.c_str(),
                  reasons_text(h.reasons).c_str());
    }
  }
  std::printf("health samples not ok, by reason:");
  for (const auto& [b, n] : obs_.reason_samples) {
    std::printf(" %s %llu", pipeline::reason_name(b), static_cast<unsigned long long>(n));
  }
  std::printf("\n");

  core::JsonWriter j;
  j.begin_object();
  j.str("machine", RigSession::machine_description());
  j.str("aborted", aborted);
  j.num("duration_s", duration_s).num("fault_every_s", opt_.fault_every_s).num("episode_s", opt_.episode_s);
  j.integer("skipped_fault_slots", skipped_slots_);
  j.begin_object("chunks")
      .integer("published", static_cast<long long>(published))
      .integer("received", static_cast<long long>(obs_.received))
      .integer("lost", lost)
      .integer("motion", static_cast<long long>(obs_.motion))
      .boolean("seq_increasing", obs_.seq_increasing)
      .end_object();
  j.begin_object("rss_kib")
      .integer("after_warmup", rss_base)
      .integer("end", rss_end)
      .integer("max", rss_max)
      .integer("growth", growth_kib)
      .num("bound", opt_.rss_growth_kib);
  j.begin_array("series");
  for (const auto& [ts, kib] : rss_kib_) j.begin_array().num(nullptr, ts).integer(nullptr, kib).end_array();
  j.end_array().end_object();
  j.begin_object("tick_p99_us").integer("median", p99_med).integer("max", p99_max).end_object();
  j.num("pointactd_cpu_s", s_.pointactd.cpu_s);
  j.begin_object("arm")
      .integer("accepted", static_cast<long long>(arm_accepted_))
      .integer("refused", static_cast<long long>(arm_refused_))
      .integer("stops", static_cast<long long>(arm_stops_))
      .integer("restarts", static_cast<long long>(arm_restarts_))
      .end_object();
  j.integer("holds_without_reason", static_cast<long long>(obs_.holds_without_reason));
  j.begin_array("holds");
  for (const Hold& h : obs_.holds) {
    j.begin_object()
        .num("start_s", h.start_s)
        .num("duration_s", h.end_s - h.start_s)
        .str("cause", h.cause)
        .str("reasons", reasons_text(h.reasons))
        .integer("worst_state", h.worst_state)
        .end_object();
  }
  j.end_array();
  j.begin_array("faults");
  for (const FaultEvent& f : faults_) {
    j.begin_object()
        .str("name", kFaults[f.kind].name)
        .num("start_s", f.start_s)
        .num("end_s", f.end_s)
        .boolean("landed", f.landed)
        .str("evidence", f.evidence)
        .num("recovered_after_s", f.recovered_s >= 0 ? f.recovered_s : NAN)
        .end_object();
  }
  j.end_array();
  j.begin_object("fault_kinds");
  for (const FaultSpec& f : kFaults) j.str(f.name, f.what);
  j.end_object();
  j.end_object();
  const std::string path = opt_.session.out + "/soak.json";
  const Status st = core::write_file_durably(path, j.text() + "\n");
  if (!st.is_ok()) {
    std::fprintf(stderr, "pointact-rig soak: %s\n", st.message());
    return 1;
  }
  std::printf("wrote %s; pointactd's log %s/pointactd.log\n", path.c_str(), opt_.session.out.c_str());
  if (!died_log.empty()) std::printf("pointactd's log:\n%s\n", died_log.c_str());
  if (!aborted.empty()) return 1;  // a soak cut short proves nothing, --check or not
  if (!opt_.check) return 0;
  std::vector<std::string> fails;
  if (published == 0 || obs_.motion == 0) fails.push_back("no chunks with motion flowed");
  if (lost != 0) fails.push_back(std::to_string(lost) + " chunks written by pointactd never arrived");
  if (!obs_.seq_increasing) fails.push_back("chunk seq did not increase");
  if (obs_.holds_without_reason != 0) fails.push_back("a hold without a reason");
  if (!rss_measured || static_cast<double>(growth_kib) > opt_.rss_growth_kib) {
    fails.push_back(rss_measured
                        ? "pointactd's resident memory grew " + std::to_string(growth_kib) + " KiB after warm-up"
                        : "pointactd's resident memory was not measured after warm-up and at the end");
  }
  if (not_landed != 0) fails.push_back(std::to_string(not_landed) + " faults did not land");
  if (unrecovered != 0) fails.push_back(std::to_string(unrecovered) + " faults pointactd did not recover from");
  for (const std::string& f : fails) std::printf("CHECK FAILED: %s\n", f.c_str());
  if (!fails.empty()) return 1;
  std::printf(
      "checks passed: no chunk lost, every hold had a reason, memory within the bound, every fault landed and "
      "pointactd recovered from each\n");
  return 0;
}

}  // namespace

int soak_main(const std::vector<std::string>& args) {
  SoakOptions o;
  const char* tool = "pointact-rig soak";
  for (std::size_t i = 0; i < args.size(); ++i) {
    const std::string& a = args[i];
    const bool takes_number = a == "--minutes" || a == "--seconds" || a == "--fault-every" || a == "--episode-s" ||
                              a == "--warmup-s" || a == "--rss-growth-kib";
    if (a == "--check") {
      o.check = true;
      continue;
    }
    if (!takes_number) {
      if (!parse_session_option(tool, args, &i, &o.session)) return 2;
      continue;
    }
    const std::string* v = option_value(tool, args, &i);
    if (v == nullptr) return 2;
    if (a == "--minutes") {
      o.duration_s = 60 * core::number_arg(tool, "--minutes", *v, 0.1, 7 * 24 * 60);
    } else if (a == "--seconds") {
      o.duration_s = core::number_arg(tool, "--seconds", *v, 5, 7 * 24 * 3600);
    } else if (a == "--fault-every") {
      // The longest fault lasts 1.5 s; recovery needs 0.5 s of clean input and some slack.
      o.fault_every_s = core::number_arg(tool, "--fault-every", *v, 3, 3600);
    } else if (a == "--episode-s") {
      o.episode_s = core::number_arg(tool, "--episode-s", *v, 5, 3600);
    } else if (a == "--warmup-s") {
      o.warmup_s = core::number_arg(tool, "--warmup-s", *v, 0, 3600);
    } else {
      o.rss_growth_kib = core::number_arg(tool, "--rss-growth-kib", *v, 0, 1e9);
    }
  }
  if (!finish_session_options(tool, &o.session)) return 2;
  return Soak(o).run();
}

}  // namespace pointact::rig
