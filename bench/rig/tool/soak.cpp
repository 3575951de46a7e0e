// pointact-rig soak: pointactd and pointact-vlm against the rig at its full rates for minutes or hours,
// with a fault injected every few seconds (peers restarting, camera and state gaps, malformed and failed
// VLM answers, stale features, clock jumps). It accounts for every chunk, samples pointactd's resident
// memory, collects tick p99 and every hold with its reasons, and with --check fails on a lost chunk, a
// hold without a reason, memory growth beyond the bound, a fault pointactd did not recover from, or a
// pointactd that died.
#include <signal.h>
#include <sys/wait.h>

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
  const char* what;
};

// In the order they are injected, round robin.
constexpr FaultSpec kFaults[] = {
    {Fault::kVlmBadReply, "vlm_bad_reply", 0, "the VLM's next answer is a malformed point reply"},
    {Fault::kCameraGap, "camera_gap", 1.5, "no camera frames for 1.5 s"},
    {Fault::kBridgeRestart, "bridge_restart", 0, "pointact-vlm stopped (SIGTERM) and started again"},
    {Fault::kStaleFeatures, "stale_features", 1.5, "VL features stamped 2 s in the past, for 1.5 s"},
    {Fault::kVlmHttpErrors, "vlm_http_errors", 0, "the VLM answers 500, then a truncated body, then a reset"},
    {Fault::kClockJumpForward, "clock_jump_forward", 1.0, "every rig stamp 5 s ahead for 1 s (a peer's clock stepped)"},
    {Fault::kArmRestart, "arm_restart", 0, "the arm-side executor destroyed and created again (its DDS endpoints too)"},
    {Fault::kStateGap, "state_gap", 0.5, "no robot state for 0.5 s"},
    {Fault::kClockJumpBack, "clock_jump_back", 1.0, "every rig stamp 5 s behind for 1 s"},
    {Fault::kVlmWrongSize, "vlm_wrong_size", 0,
     "the VLM answers in pixels of a 2.56x larger image, then with a body that is no completion"},
};
constexpr int kNumFaults = static_cast<int>(sizeof kFaults / sizeof kFaults[0]);

// Holds for these reasons are the safety envelope refusing the head's output (the rig's head has random
// weights, so its chunks leave the workspace now and then), not an input fault: pointactd's inputs are
// fine again once health names nothing else.
constexpr std::uint32_t kPolicyReasons = msgs::bit(msgs::Reason::kOutsideWorkspace) |
                                         msgs::bit(msgs::Reason::kStepLimit) | msgs::bit(msgs::Reason::kGripperRange);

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
  double episode_s = 20;
  double warmup_s = 30;          ///< resident memory is measured from here (start-up, discovery, first episode)
  double rss_growth_kib = 2048;  ///< --check: allowed growth of pointactd's resident memory after warm-up
  bool check = false;
};

struct FaultEvent {
  int kind = 0;
  double start_s = 0, end_s = 0;
  double recovered_s = -1;  ///< from the fault's end to the next motion chunk (−1: none before the next fault)
};

struct Hold {
  double start_s = 0, end_s = -1;
  std::uint32_t reasons = 0;
  std::uint8_t worst_state = 0;
  std::string cause;
};

// What pointactd said, taken by its own thread so that a main loop busy restarting a peer or rendering
// loses nothing: chunks (keep-last 1) and health are drained every millisecond.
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
  std::vector<Hold> holds;
  bool hold_open = false;
  std::map<int, std::uint64_t> reason_samples;  ///< non-ok health samples naming each reason bit
  std::vector<std::uint32_t> tick_p99_us;
  std::vector<std::pair<double, std::uint32_t>> input_ok_s;  ///< health samples whose reasons are policy's only
  std::function<void(const msgs::ActionChunk&)> on_chunk;    ///< called with each chunk (not under mu)

  dds::Reader<msgs::ActionChunk> chunk_rd;  ///< a monitor (keeps 256): a late take loses nothing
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
    if (h.state != 0) {
      for (int b = 0; b < msgs::kNumReasons; ++b) {
        if ((h.reasons & (1u << b)) != 0) ++reason_samples[b];
      }
    }
    if ((h.reasons & ~kPolicyReasons) == 0) input_ok_s.emplace_back(t, h.reasons);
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

class Soak {
 public:
  explicit Soak(SoakOptions o) : opt_(std::move(o)) {}
  int run();

 private:
  bool inject(int kind, double t, std::string* error);
  bool restart_arm(std::string* error);
  void stop_arm();
  int report(double duration_s, bool died, const std::string& died_log);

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
  std::uint64_t arm_accepted_ = 0, arm_refused_ = 0, arm_stops_ = 0, arm_restarts_ = 0;
  // Fault state the main loop applies to what it publishes.
  double camera_off_until_ = -1, state_off_until_ = -1, stale_features_until_ = -1, skew_until_ = -1;
  std::int64_t skew_ns_ = 0;
  std::vector<FaultEvent> faults_;
  std::vector<double> episode_starts_s_;
  std::vector<std::pair<double, long long>> rss_;  ///< (s, KiB) once a second
  Observer obs_;
  std::atomic<std::uint64_t> current_episode_{0};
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
  arm_loop_.reset();
}

bool Soak::inject(int kind, double t, std::string* error) {
  const FaultSpec& f = kFaults[kind];
  faults_.push_back({kind, t, t + f.duration_s, -1});
  switch (f.fault) {
    case Fault::kVlmBadReply:
      s_.vlm_server->push_fault(VlmFault::kBadReply);
      break;
    case Fault::kCameraGap:
      camera_off_until_ = t + f.duration_s;
      break;
    case Fault::kBridgeRestart:
      if (!s_.restart_bridge(error)) return false;
      break;
    case Fault::kStaleFeatures:
      stale_features_until_ = t + f.duration_s;
      break;
    case Fault::kVlmHttpErrors:
      s_.vlm_server->push_fault(VlmFault::kHttp500);
      s_.vlm_server->push_fault(VlmFault::kTruncatedBody);
      s_.vlm_server->push_fault(VlmFault::kReset);
      break;
    case Fault::kClockJumpForward:
    case Fault::kClockJumpBack:
      skew_ns_ = (f.fault == Fault::kClockJumpForward ? 5 : -5) * 1'000'000'000LL;
      skew_until_ = t + f.duration_s;
      break;
    case Fault::kArmRestart:
      ++arm_restarts_;
      if (!restart_arm(error)) return false;
      break;
    case Fault::kStateGap:
      state_off_until_ = t + f.duration_s;
      break;
    case Fault::kVlmWrongSize:
      s_.vlm_server->push_fault(VlmFault::kWrongSize);
      s_.vlm_server->push_fault(VlmFault::kMalformedBody);
      break;
  }
  return true;
}

int Soak::run() {
  std::printf(
      "pointact soak: pointactd and pointact-vlm against the rig on loopback DDS domain %d for %.0f s, a fault "
      "every %.1f s (%d kinds, round robin), episodes of %.0f s\n",
      opt_.session.domain, opt_.duration_s, opt_.fault_every_s, kNumFaults, opt_.episode_s);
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
  if (!restart_arm(&err)) {
    std::fprintf(stderr, "pointact-rig soak: %s\n", err.c_str());
    return 1;
  }
  t0_ns_ = core::monotonic_ns();
  std::atomic<bool> obs_stop{false};
  std::thread obs_thread([&] { obs_.run(t0_ns_, &obs_stop); });

  BackboneConfig bb;
  bb.width = opt_.session.vl_width;
  EpisodeSpec spec;
  Scene scene;
  RgbdFrame frame;
  std::uint64_t episode_id = 1000;
  int next_fault = 0, task = -1;
  double episode_end = -1, next_fault_t = 7.5, last_state = -1, last_features = -1, last_render = -1, last_rss = -1,
         last_step = 0, last_progress = 0;
  bool died = false;
  std::string died_log;
  double t = 0;
  for (;;) {
    t = static_cast<double>(core::monotonic_ns() - t0_ns_) / 1e9;
    if (t >= opt_.duration_s) break;
    if (t >= episode_end) {  // the next task, objects and start pose
      task = (task + 1) % 3;
      const int n = static_cast<int>(episode_starts_s_.size());
      spec = EpisodeSpec{};
      spec.name = std::string("soak ") + kTasks[task].instruction;
      spec.instruction = kTasks[task].instruction;
      spec.target = kTasks[task].target;
      spec.placement = kTasks[task].placement;
      spec.objects_shift_m = Eigen::Vector2d(0.02 * ((n % 5) - 2), 0.015 * ((n % 3) - 1));
      spec.mode = ArmMode::kServoToTarget;
      spec.vlm.latency_s = 0.2;
      scene = make_tabletop_scene(spec.objects_shift_m);
      {
        std::lock_guard<std::mutex> lock(shared_.mu);
        arm_.reset(Eigen::Vector3d(0.42 + 0.01 * (n % 4), -0.03 + 0.02 * (n % 3), 0.30));
      }
      s_.begin_episode(&spec, scene.find(spec.target), scene.find(spec.placement));
      ++episode_id;
      current_episode_ = episode_id;
      msgs::Instruction ins{};
      ins.stamp_ns = core::now_ns();
      ins.episode_id = episode_id;
      ins.text_length = msgs::set_text(ins.text, sizeof ins.text, spec.instruction.c_str());
      (void)s_.peer.instruction.write(ins);
      episode_starts_s_.push_back(t);
      episode_end = t + opt_.episode_s;
    }
    if (t >= next_fault_t) {
      if (!inject(next_fault, t, &err)) {
        std::fprintf(stderr, "pointact-rig soak: fault %s: %s\n", kFaults[next_fault].name, err.c_str());
        break;
      }
      next_fault = (next_fault + 1) % kNumFaults;
      next_fault_t += opt_.fault_every_s;
    }
    {
      std::lock_guard<std::mutex> lock(shared_.mu);
      arm_.step(t, t - last_step, &scene);
    }
    last_step = t;
    const std::int64_t stamp = core::now_ns() + (t < skew_until_ ? skew_ns_ : 0);
    if (t - last_state >= 0.01 && t >= state_off_until_) {
      msgs::RobotState st{};
      {
        std::lock_guard<std::mutex> lock(shared_.mu);
        arm_.fill_state(&st);
      }
      st.stamp_ns = stamp;
      (void)s_.peer.state.write(st);
      last_state = t;
    }
    if (t - last_features >= 0.1) {
      const std::int64_t fs = t < stale_features_until_ ? stamp - 2'000'000'000LL : stamp;
      make_vl_features(bb, spec.instruction, episode_id, fs, s_.features.get());
      (void)s_.peer.features.write(*s_.features);
      last_features = t;
    }
    if (t - last_render >= 1.0 / 15 && t >= camera_off_until_) {
      if (!s_.renderer->render(scene, &frame, &err)) {
        std::fprintf(stderr, "pointact-rig soak: %s\n", err.c_str());
        break;
      }
      s_.cam.publish(frame, scene.color, stamp);
      s_.remember_frame({stamp, frame.mask, frame.rgb, scene});
      last_render = t;
    }
    while (s_.grounding_rd.take(s_.grounding.get())) {
    }
    if (t - last_rss >= 1.0) {
      int status = 0;
      if (waitpid(s_.pointactd.pid, &status, WNOHANG) == s_.pointactd.pid) {
        s_.pointactd.pid = -1;
        died = true;
        died_log = read_log(opt_.session.out + "/pointactd.log");
        std::fprintf(stderr, "pointact-rig soak: pointactd exited at %.1f s (status %d)\n", t, status);
        break;
      }
      rss_.emplace_back(t, rss_kib(s_.pointactd.pid));
      last_rss = t;
    }
    if (t - last_progress >= 30) {
      std::lock_guard<std::mutex> lock(obs_.mu);
      std::printf("[%3d:%02d] chunks received %llu (%llu motion), faults %zu, holds %zu, pointactd %.1f MiB\n",
                  static_cast<int>(t) / 60, static_cast<int>(t) % 60, static_cast<unsigned long long>(obs_.received),
                  static_cast<unsigned long long>(obs_.motion), faults_.size(), obs_.holds.size(),
                  static_cast<double>(rss_.back().second) / 1024);
      std::fflush(stdout);
      last_progress = t;
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(2));
  }
  // The end: inputs stop, so pointactd holds once and then publishes nothing; after a quiet second its
  // count of chunks published is final and must equal what arrived.
  s_.end_episode();
  std::this_thread::sleep_for(std::chrono::milliseconds(1500));
  obs_stop = true;
  obs_thread.join();
  end_s_ = static_cast<double>(core::monotonic_ns() - t0_ns_) / 1e9;
  stop_arm();
  const double duration_s = t;
  if (!died) s_.stop();
  return report(duration_s, died, died_log);
}

int Soak::report(double duration_s, bool died, const std::string& died_log) {
  std::lock_guard<std::mutex> lock(obs_.mu);
  if (obs_.hold_open) obs_.holds.back().end_s = end_s_;
  // A hold's cause: the most recent event at or before its start (a fault, whose window is its duration
  // plus 2 s to recover, or an episode's start, 3 s: no grounding yet), else unexplained. A heuristic:
  // a fault can act later (a queued VLM fault waits for the next request), so the reasons are the facts.
  std::map<std::string, std::pair<int, double>> by_cause;  // cause -> (holds, seconds)
  std::map<std::string, std::uint32_t> cause_reasons;
  for (Hold& h : obs_.holds) {
    // The end: inputs stop on purpose.
    double latest = h.start_s >= duration_s ? 1e300 : -1;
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
    if ((h.reasons & ~kPolicyReasons) == 0) h.cause = "policy_output";
    by_cause[h.cause].first += 1;
    by_cause[h.cause].second += h.end_s - h.start_s;
    cause_reasons[h.cause] |= h.reasons;
  }
  // Recovery: the first motion chunk after the fault's end, or the first health sample naming no input
  // problem (a hold for the policy's output only), before the next fault.
  int unrecovered = 0;
  double worst_recovery_s = 0;
  for (std::size_t i = 0; i < faults_.size(); ++i) {
    FaultEvent& f = faults_[i];
    const double limit = i + 1 < faults_.size() ? faults_[i + 1].start_s : duration_s;
    double first = 1e300;
    const auto it = std::upper_bound(obs_.motion_s.begin(), obs_.motion_s.end(), f.end_s);
    if (it != obs_.motion_s.end()) first = *it;
    const auto ok = std::upper_bound(obs_.input_ok_s.begin(), obs_.input_ok_s.end(),
                                     std::make_pair(f.end_s, std::numeric_limits<std::uint32_t>::max()));
    if (ok != obs_.input_ok_s.end()) first = std::min(first, ok->first);
    if (first <= limit) {
      f.recovered_s = first - f.end_s;
      worst_recovery_s = std::max(worst_recovery_s, f.recovered_s);
    } else if (limit - f.end_s >= 1.0) {  // a fault at the very end has had no time to recover
      ++unrecovered;
    }
  }
  const std::uint64_t published = obs_.have_health ? obs_.last_health.chunks_published : 0;
  const long long lost = static_cast<long long>(published) - static_cast<long long>(obs_.received);
  // Growth: the peak of the last window against the peak of the first window after warm-up (peaks,
  // because the allocator returns and takes pages as DDS buffers come and go).
  const double warm = std::min(opt_.warmup_s, duration_s / 4);
  const double window = std::clamp((duration_s - warm) / 4, 1.0, 30.0);
  long long rss_base = -1, rss_end = -1, rss_max = -1;
  for (const auto& [ts, kib] : rss_) {
    if (kib < 0) continue;
    if (ts >= warm && ts <= warm + window) rss_base = std::max(rss_base, kib);
    if (ts >= duration_s - window) rss_end = std::max(rss_end, kib);
    rss_max = std::max(rss_max, kib);
  }
  const long long growth_kib = rss_base >= 0 && rss_end >= 0 ? rss_end - rss_base : 0;
  std::vector<std::uint32_t> p99 = obs_.tick_p99_us;
  const std::uint32_t p99_max = p99.empty() ? 0 : *std::max_element(p99.begin(), p99.end());
  const std::uint32_t p99_med = core::percentile_in_place(p99.data(), p99.size(), 50);

  std::printf("\n== soak: %.0f s, %zu faults, %zu episodes\n", duration_s, faults_.size(), episode_starts_s_.size());
  std::printf("chunks: published %llu (pointactd's count), received %llu, lost %lld; %llu with motion; seq %s\n",
              static_cast<unsigned long long>(published), static_cast<unsigned long long>(obs_.received), lost,
              static_cast<unsigned long long>(obs_.motion), obs_.seq_increasing ? "increasing" : "NOT increasing");
  std::printf(
      "pointactd resident memory: %.2f MiB after warm-up, %.2f MiB at the end, max %.2f MiB: growth %+lld KiB "
      "(bound %.0f KiB)\n",
      static_cast<double>(rss_base) / 1024, static_cast<double>(rss_end) / 1024, static_cast<double>(rss_max) / 1024,
      growth_kib, opt_.rss_growth_kib);
  for (const Observer::SeqAnomaly& a : obs_.seq_anomalies) {
    std::printf("  chunk seq %llu after %llu at %.2f s\n", static_cast<unsigned long long>(a.seq),
                static_cast<unsigned long long>(a.after), a.t_s);
  }
  std::printf("tick p99 (pointactd's health, %llu samples): median %u us, max %u us; pointactd CPU %.1f s\n",
              static_cast<unsigned long long>(obs_.health_samples), p99_med, p99_max, s_.pointactd.cpu_s);
  std::printf(
      "arm-side executor: %llu chunks followed, %llu refused, %llu stops, %llu restarts (the simulated arm "
      "follows the scripted servo, not these setpoints)\n",
      static_cast<unsigned long long>(arm_accepted_), static_cast<unsigned long long>(arm_refused_),
      static_cast<unsigned long long>(arm_stops_), static_cast<unsigned long long>(arm_restarts_));
  std::printf(
      "faults: %d not followed by motion or a health sample without an input problem before the next; slowest "
      "recovery %.2f s\n",
      unrecovered, worst_recovery_s);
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
  j.num("duration_s", duration_s).num("fault_every_s", opt_.fault_every_s).num("episode_s", opt_.episode_s);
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
  for (const auto& [ts, kib] : rss_) j.begin_array().num(nullptr, ts).integer(nullptr, kib).end_array();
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
  if (!opt_.check) return died ? 1 : 0;
  std::vector<std::string> fails;
  if (died) fails.push_back("pointactd died:\n" + died_log);
  if (published == 0 || obs_.motion == 0) fails.push_back("no chunks with motion flowed");
  if (lost != 0) fails.push_back(std::to_string(lost) + " chunks published by pointactd never arrived");
  if (!obs_.seq_increasing) fails.push_back("chunk seq did not increase");
  if (obs_.holds_without_reason != 0) fails.push_back("a hold without a reason");
  if (rss_base < 0 || static_cast<double>(growth_kib) > opt_.rss_growth_kib) {
    fails.push_back("pointactd's resident memory grew " + std::to_string(growth_kib) + " KiB after warm-up");
  }
  if (unrecovered != 0) fails.push_back(std::to_string(unrecovered) + " faults pointactd did not recover from");
  for (const std::string& f : fails) std::printf("CHECK FAILED: %s\n", f.c_str());
  if (!fails.empty()) return 1;
  std::printf(
      "checks passed: no chunk lost, every hold had a reason, memory within the bound, recovery from every "
      "fault\n");
  return 0;
}

}  // namespace

int soak_main(const std::vector<std::string>& args) {
  SoakOptions o;
  const char* tool = "pointact-rig soak";
  for (std::size_t i = 0; i < args.size(); ++i) {
    auto value = [&]() -> std::string {
      if (i + 1 >= args.size()) {
        std::fprintf(stderr, "%s: %s needs a value\n", tool, args[i].c_str());
        std::exit(2);
      }
      return args[++i];
    };
    if (args[i] == "--minutes") {
      o.duration_s = 60 * core::number_arg(tool, "--minutes", value(), 0.1, 7 * 24 * 60);
    } else if (args[i] == "--seconds") {
      o.duration_s = core::number_arg(tool, "--seconds", value(), 5, 7 * 24 * 3600);
    } else if (args[i] == "--fault-every") {
      o.fault_every_s = core::number_arg(tool, "--fault-every", value(), 2, 3600);
    } else if (args[i] == "--episode-s") {
      o.episode_s = core::number_arg(tool, "--episode-s", value(), 5, 3600);
    } else if (args[i] == "--warmup-s") {
      o.warmup_s = core::number_arg(tool, "--warmup-s", value(), 0, 3600);
    } else if (args[i] == "--rss-growth-kib") {
      o.rss_growth_kib = core::number_arg(tool, "--rss-growth-kib", value(), 0, 1e9);
    } else if (args[i] == "--check") {
      o.check = true;
    } else if (!parse_session_option(tool, args, &i, &o.session)) {
      return 2;
    }
  }
  if (!finish_session_options(tool, &o.session)) return 2;
  return Soak(o).run();
}

}  // namespace pointact::rig
