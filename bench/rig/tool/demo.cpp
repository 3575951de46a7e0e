// pointact-rig demo: starts pointactd (a child process) on loopback DDS and plays camera, VLM,
// backbone, arm and operator against it for a few pick-and-place episodes, then reports.
#include <signal.h>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <memory>
#include <mutex>
#include <thread>

#include "demo_types.h"
#include "pointact/arm/arm_loop.h"
#include "pointact/core/clock.h"
#include "pointact/geometry/lift.h"
#include "pointact/msgs/msgs.h"
#include "pointact/rig/backbone_sim.h"
#include "pointact/rig/blend_replay.h"
#include "pointact/rig/episode_setup.h"
#include "rig_session.h"
#include "rig_tool.h"

namespace pointact::rig {

namespace {

struct Options {
  SessionOptions session;
  bool short_run = false, check = false;
  /// The grasp episodes move the arm with a scripted servo to pointactd's target point instead of the
  /// policy's chunks: for models without a skill (the tests' random-weight fixtures).
  bool servo = false;
};

class Demo {
 public:
  explicit Demo(Options o) : opt_(std::move(o)) {}
  int run();

 private:
  bool run_episode(const EpisodeSpec& spec, std::uint64_t id, EpisodeResult* r, std::string* error);
  void print(const EpisodeResult& r) const;

  Options opt_;
  RigSession s_;
  std::int64_t pointactd_killed_ns_ = 0;  ///< when the last episode SIGKILLed it (its CPU time ends there)
};

bool Demo::run_episode(const EpisodeSpec& spec, std::uint64_t id, EpisodeResult* r, std::string* error) {
  r->spec = spec;
  r->episode_id = id;
  Scene scene = make_tabletop_scene(spec.objects_shift_m);
  const int target_idx = scene.find(spec.target), place_idx = scene.find(spec.placement);
  if (target_idx < 0 || place_idx < 0) {
    *error = "episode '" + spec.name + "': unknown body";
    return false;
  }
  ArmSim arm(ArmConfig{}, Eigen::Vector3d(0.45, 0.0, 0.30));
  arm.set_mode(spec.mode);
  // Chunk-executing episodes: the arm follows the arm-side executor (runtime/arm), which takes the
  // chunks from DDS itself at 500 Hz, as pointact-arm does on a robot.
  SharedArm shared;
  shared.arm = &arm;
  std::unique_ptr<arm::ArmLoop> arm_loop;
  std::atomic<bool> arm_stop{false};
  std::thread arm_thread;
  const bool follow = spec.mode == ArmMode::kFollowSetpoints;
  if (follow) {
    const Status st = arm::ArmLoop::create(rig_executor_config(), s_.pp.handle(), 60, &arm_loop);
    if (!st.is_ok()) {
      *error = st.message();
      return false;
    }
    arm_thread = std::thread([&] { arm_loop->run(&arm_stop, shared.io()); });
  }
  msgs::RobotState start_state{};
  {
    std::lock_guard<std::mutex> lock(shared.mu);
    arm.fill_state(&start_state);
  }
  std::vector<RecordedChunk> recorded;
  msgs::Instruction ins{};
  ins.stamp_ns = core::now_ns();
  ins.episode_id = id;
  ins.text_length = msgs::set_text(ins.text, sizeof ins.text, spec.instruction.c_str());
  (void)s_.peer.instruction.write(ins);
  s_.begin_episode(spec, target_idx, place_idx);
  // However the episode ends, the server stops answering for it.
  struct EndOfEpisode {
    RigSession* s;
    ~EndOfEpisode() { s->end_episode(); }
  } end_of_episode{&s_};
  // The VLM's first answer is broken text: it must reach pointactd through the bridge and give no motion.
  if (spec.malformed_first) s_.vlm_server->push_fault(VlmFault::kBadReply);
  RgbdFrame frame;
  const auto t0 = std::chrono::steady_clock::now();
  double last_state = -1, last_render = -1, last_features = -1, last_step = 0;
  bool good_sent = false;
  double malformed_t = -1, placed_at_s = -1;
  std::uint64_t last_seq = 0;
  msgs::ActionChunk chunk;
  msgs::Health health;
  BackboneConfig bb;
  bb.width = opt_.session.vl_width;
  for (;;) {
    const double t = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    if (t > spec.max_s || (spec.mode == ArmMode::kServoToTarget && arm.servo_done())) break;
    if (follow && spec.kill_pointactd_at_s < 0 && placed_at_s < 0) {
      std::lock_guard<std::mutex> lock(shared.mu);
      if (check_placement(scene, target_idx, place_idx, arm.carried()).placed) placed_at_s = t;
    }
    if (placed_at_s >= 0 && t > placed_at_s + 0.5) break;  // placed: the policy's episode is over
    if (r->arm.killed_mono_ns > 0 && t > r->arm.killed_at_s + 1.0) break;
    {
      std::lock_guard<std::mutex> lock(shared.mu);
      arm.step(t, t - last_step, &scene);
    }
    last_step = t;
    const std::int64_t now = core::now_ns();
    if (t - last_state >= 0.01) {
      msgs::RobotState st{};
      {
        std::lock_guard<std::mutex> lock(shared.mu);
        arm.fill_state(&st);
      }
      st.stamp_ns = now;
      (void)s_.peer.state.write(st);
      last_state = t;
    }
    if (t - last_features >= 0.1) {
      s_.publish_backbone(bb, frame, spec.instruction, id, now);
      last_features = t;
    }
    if (t - last_render >= 1.0 / 15) {
      if (!s_.renderer->render(scene, &frame, error)) {
        if (follow) arm_stop = true, arm_thread.join();
        return false;
      }
      s_.cam.publish(frame, scene.color, now);
      s_.remember_frame({now, frame.mask, frame.rgb, scene});
      last_render = t;
    }
    // Groundings come from pointact-vlm (the stand-in server's answers, through the bridge): without
    // points, the reply was malformed (pointactd must refuse it); with points, a good one.
    while (s_.grounding_rd.take(s_.grounding.get())) {
      if (s_.grounding->episode_id != id) continue;
      r->grounding_latency_ms.push_back(s_.grounding->request_latency_us / 1e3);
      if (s_.grounding->num_points == 2) {
        good_sent = true;
        r->grounded = true;
        // Ground truth for exactly the pixels grounded, in exactly the frame they were grounded in.
        std::lock_guard<std::mutex> lock(s_.oracle.mu);
        for (const StoredFrame& f : s_.oracle.frames) {
          if (f.stamp_ns != s_.grounding->source_stamp_ns) continue;
          const int w = scene.color.width, h = scene.color.height;
          Eigen::Vector2d t_uv, p_uv;
          const msgs::GroundingPoint& gt = s_.grounding->points[0];
          const msgs::GroundingPoint& gp = s_.grounding->points[1];
          if (geometry::normalized_to_pixel(gt.u, gt.v, w, h, &t_uv) != geometry::GeomStatus::kOk ||
              geometry::normalized_to_pixel(gp.u, gp.v, w, h, &p_uv) != geometry::GeomStatus::kOk) {
            break;
          }
          r->target_px = {t_uv.x(), t_uv.y()};
          r->placement_px = {p_uv.x(), p_uv.y()};
          int b = -1;
          raycast(f.scene, t_uv.x(), t_uv.y(), &r->truth_target_m, &b);
          raycast(f.scene, p_uv.x(), p_uv.y(), &r->truth_placement_m, &b);
          r->snapshot.width = w;
          r->snapshot.height = h;
          r->snapshot.rgb = f.rgb;
          r->scene_at_grounding = f.scene;
          break;
        }
      } else {
        ++r->malformed_sent;
        if (malformed_t < 0) malformed_t = t;
      }
    }
    // The last second of a chunk-executing episode: pointactd dies (SIGKILL) mid-stream, while the
    // executor follows its chunks (0.1 s of tracking setpoints at 500 Hz); the executor must bring the
    // arm to a hold by itself. A fixed kill time raced the first chunk on slow builds (ASan, a loaded
    // CI machine: a 0.7 s head), which left nothing followed to kill.
    constexpr std::uint64_t kTrackingBeforeKill = 50;
    const bool tracked = shared.tracking_setpoints.load(std::memory_order_relaxed) >= kTrackingBeforeKill;
    if (follow && spec.kill_pointactd_at_s > 0 && t >= spec.kill_pointactd_at_s && (tracked || t >= spec.max_s - 1.0) &&
        r->arm.killed_mono_ns == 0 && s_.pointactd.pid > 0) {
      kill(s_.pointactd.pid, SIGKILL);
      r->arm.killed_mono_ns = core::monotonic_ns();
      r->arm.killed_at_s = t;
      pointactd_killed_ns_ = r->arm.killed_mono_ns;
    }
    while (s_.peer.chunk.take(&chunk)) {
      if (chunk.episode_id != id) continue;
      ++r->chunks;
      if (chunk.seq <= last_seq) r->seq_increasing = false;
      last_seq = chunk.seq;
      if (chunk.kind != static_cast<std::uint8_t>(msgs::ChunkKind::kMotion)) continue;
      ++r->motion_chunks;
      if (malformed_t >= 0 && !good_sent) ++r->motion_while_malformed;
      r->inference_us.push_back(chunk.inference_latency_us);
      r->chunk_age_ms.push_back((now - chunk.observation_stamp_ns) / 1e6);
      const Eigen::Vector3d tp(chunk.target_point_m[0], chunk.target_point_m[1], chunk.target_point_m[2]);
      if (chunk.subgoal == 0 && !r->have_target) r->target_m = tp, r->have_target = true;
      if (chunk.subgoal == 1 && !r->have_placement) {
        r->placement_m = tp;
        r->have_placement = true;
        r->switch_time_s = t;
      }
      if (follow && recorded.size() < 4096) {
        recorded.push_back({chunk, arm::TimePoint{core::now_ns(), core::monotonic_ns()}});
      }
      if (!follow) arm.on_chunk(chunk);
    }
    while (s_.peer.health.take(&health)) {
      if (health.episode_id != id) continue;
      if ((health.reasons & msgs::bit(msgs::Reason::kGroundingMalformed)) != 0) r->malformed_reason_seen = true;
      r->tick_p50_us = health.tick_latency_p50_us;
      r->tick_p99_us = health.tick_latency_p99_us;
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(2));
  }
  if (follow) {
    arm_stop = true;
    arm_thread.join();
    const arm::JitterSummary j = arm::summarize_periods(arm_loop->stats());
    r->arm.ran = true;
    r->arm.period_p50_us = j.p50_us;
    r->arm.period_p99_us = j.p99_us;
    r->arm.period_max_us = j.max_us;
    r->arm.periods = j.count;
    const core::LatencyStats& lat = arm_loop->stats().chunk_to_setpoint;
    r->arm.chunk_to_setpoint_p50_us = static_cast<double>(lat.percentile(50)) / 1e3;
    r->arm.chunk_to_setpoint_p99_us = static_cast<double>(lat.percentile(99)) / 1e3;
    const arm::ExecutorStats& es = arm_loop->executor().stats();
    r->arm.accepted = es.motion_accepted;
    r->arm.refused = es.refused;
    r->arm.stops = es.stops;
    r->arm.limited = es.limited_setpoints;
    // held_since is the last entry into the hold: with the executor holding at the end, a hold entered
    // before the kill (chunks that expired first, on a loaded machine) was never left, so the arm stood
    // still from the kill on (0 ms).
    const std::int64_t held = arm_loop->stats().held_since_mono_ns;
    const bool holding_at_end = arm_loop->executor().state() == arm::ExecState::kHolding;
    if (r->arm.killed_mono_ns > 0 && holding_at_end) {
      r->arm.kill_to_hold_ms =
          held > r->arm.killed_mono_ns ? static_cast<double>(held - r->arm.killed_mono_ns) / 1e6 : 0.0;
      r->arm.held_before_kill = held <= r->arm.killed_mono_ns;
      r->arm.stop_cause = arm::exec_event_name(arm_loop->executor().last_stop());
    }
    r->arm.setpoints = es.setpoints;
    // The same recorded chunks through the executor with and without crossfading: with the rig's
    // limits, and with limits out of the way (what the blend alone does to the trajectory).
    arm::ExecutorConfig cf = rig_executor_config(), none = cf;
    none.blend = arm::BlendMode::kNone;
    const double* p0 = start_state.tcp_position_m;
    const double* w0 = start_state.tcp_rotvec_rad;
    const double g0 = start_state.finger_width_m[0] + start_state.finger_width_m[1];
    r->arm.crossfade = replay_boundary_accel(cf, p0, w0, g0, recorded);
    r->arm.no_blend = replay_boundary_accel(none, p0, w0, g0, recorded);
    for (arm::ExecutorConfig* c : {&cf, &none}) {
      c->max_speed_mps = c->max_rot_speed_radps = 1e3;
      c->max_accel_mps2 = c->max_rot_accel_radps2 = 1e6;
    }
    r->arm.crossfade_unlimited = replay_boundary_accel(cf, p0, w0, g0, recorded);
    r->arm.no_blend_unlimited = replay_boundary_accel(none, p0, w0, g0, recorded);
  }
  {
    s_.end_episode();
    std::lock_guard<std::mutex> lock(s_.oracle.mu);
    if (r->snapshot.rgb.empty() && !s_.oracle.frames.empty()) {
      r->snapshot.width = scene.color.width;
      r->snapshot.height = scene.color.height;
      r->snapshot.rgb = s_.oracle.frames.back().rgb;
      r->scene_at_grounding = s_.oracle.frames.back().scene;
    }
  }
  r->duration_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  r->final_tcp_m = arm.position();
  r->final_object_m = scene.bodies[static_cast<std::size_t>(target_idx)].T_base_body.translation();
  const Eigen::Vector3d pc = top_center(scene.bodies[static_cast<std::size_t>(place_idx)]);
  r->object_to_placement_mm = 1e3 * std::hypot(r->final_object_m.x() - pc.x(), r->final_object_m.y() - pc.y());
  r->placed = check_placement(scene, target_idx, place_idx, arm.carried()).placed;
  for (const TrajectorySample& s : arm.trajectory()) r->tcp_path.push_back(s.p_base_m);

  return true;
}

void Demo::print(const EpisodeResult& e) const {
  std::printf("\n== episode %llu: %s — \"%s\" (arm: %s)\n", static_cast<unsigned long long>(e.episode_id),
              e.spec.name.c_str(), e.spec.instruction.c_str(),
              e.spec.mode == ArmMode::kServoToTarget ? "servo to pointactd's target point (scripted, not the policy)"
                                                     : "the policy: the executor's setpoints from pointactd's chunks");
  if (e.malformed_sent > 0) {
    std::printf(
        "   malformed VLM replies: %d sent, motion chunks while only those existed: %d, health said "
        "grounding_malformed: %s\n",
        e.malformed_sent, e.motion_while_malformed, e.malformed_reason_seen ? "yes" : "no");
  }
  if (!e.grounding_latency_ms.empty()) {
    std::printf("   groundings through pointact-vlm: %zu (%d malformed), request latency p50/p99 %.0f/%.0f ms\n",
                e.grounding_latency_ms.size(), e.malformed_sent, percentile(e.grounding_latency_ms, 50),
                percentile(e.grounding_latency_ms, 99));
  }
  if (!e.grounded) {
    std::printf("   not grounded (no usable VLM reply)\n");
  } else {
    std::printf("   grounded pixels: target (%.1f, %.1f), placement (%.1f, %.1f)\n", e.target_px.u, e.target_px.v,
                e.placement_px.u, e.placement_px.v);
  }
  if (e.have_target) {
    std::printf("   target 3D    (%.4f, %.4f, %.4f) m vs truth (%.4f, %.4f, %.4f): %.2f mm\n", e.target_m.x(),
                e.target_m.y(), e.target_m.z(), e.truth_target_m.x(), e.truth_target_m.y(), e.truth_target_m.z(),
                1e3 * (e.target_m - e.truth_target_m).norm());
  }
  if (e.have_placement) {
    std::printf("   placement 3D (%.4f, %.4f, %.4f) m vs truth (%.4f, %.4f, %.4f): %.2f mm\n", e.placement_m.x(),
                e.placement_m.y(), e.placement_m.z(), e.truth_placement_m.x(), e.truth_placement_m.y(),
                e.truth_placement_m.z(), 1e3 * (e.placement_m - e.truth_placement_m).norm());
    std::printf("   sub-goal switch to placement at %.2f s\n", e.switch_time_s);
  } else {
    std::printf("   no sub-goal switch\n");
  }
  std::printf(
      "   chunks %d (%d with motion, seq increasing: %s); head p50/p99 %.0f/%.0f us; chunk age at the arm p50/p99 "
      "%.1f/%.1f ms; tick p50/p99 %u/%u us\n",
      e.chunks, e.motion_chunks, e.seq_increasing ? "yes" : "NO", percentile(e.inference_us, 50),
      percentile(e.inference_us, 99), percentile(e.chunk_age_ms, 50), percentile(e.chunk_age_ms, 99), e.tick_p50_us,
      e.tick_p99_us);
  if (e.arm.ran) {
    const ArmFigures& a = e.arm;
    std::printf(
        "   executor (runtime/arm, in-process, 500 Hz): %llu setpoints, period p50/p99/max %.0f/%.0f/%.0f us; chunk "
        "publish -> first setpoint p50/p99 %.2f/%.2f ms; %llu chunks followed, %llu refused, %llu stops, %llu "
        "setpoints shaped by the limits\n",
        static_cast<unsigned long long>(a.setpoints), a.period_p50_us, a.period_p99_us, a.period_max_us,
        a.chunk_to_setpoint_p50_us / 1e3, a.chunk_to_setpoint_p99_us / 1e3, static_cast<unsigned long long>(a.accepted),
        static_cast<unsigned long long>(a.refused), static_cast<unsigned long long>(a.stops),
        static_cast<unsigned long long>(a.limited));
    std::printf(
        "   peak setpoint acceleration within 100 ms of a chunk boundary (%d boundaries, recorded chunks replayed): "
        "crossfade %.2f m/s2 (mean %.2f), no blend %.2f m/s2 (mean %.2f) with the rig's limits; %.1f vs %.1f m/s2 "
        "(mean %.1f vs %.1f) with the limits lifted\n",
        a.crossfade.boundaries, a.crossfade.peak_mps2, a.crossfade.mean_peak_mps2, a.no_blend.peak_mps2,
        a.no_blend.mean_peak_mps2, a.crossfade_unlimited.peak_mps2, a.no_blend_unlimited.peak_mps2,
        a.crossfade_unlimited.mean_peak_mps2, a.no_blend_unlimited.mean_peak_mps2);
  }
  if (e.arm.killed_mono_ns > 0) {
    if (e.arm.kill_to_hold_ms >= 0) {
      if (e.arm.held_before_kill) {
        std::printf(
            "   pointactd killed with SIGKILL at %.1f s: the executor was already holding (stopped by %s before the "
            "kill) and stayed holding; the kill-to-hold path was not exercised\n",
            e.arm.killed_at_s, e.arm.stop_cause.c_str());
      } else {
        std::printf(
            "   pointactd killed with SIGKILL at %.1f s: the executor held the arm %.0f ms later (stopped by %s)\n",
            e.arm.killed_at_s, e.arm.kill_to_hold_ms, e.arm.stop_cause.c_str());
      }
    } else {
      std::printf("   pointactd killed with SIGKILL at %.1f s: the executor did NOT come to a hold\n",
                  e.arm.killed_at_s);
    }
  }
  std::printf(
      "   gripper ended at (%.3f, %.3f, %.3f) m; the object is %.0f mm (xy) from the placement centre after %.1f s\n",
      e.final_tcp_m.x(), e.final_tcp_m.y(), e.final_tcp_m.z(), e.object_to_placement_mm, e.duration_s);
  if (e.arm.killed_mono_ns == 0) {
    std::printf("   result: %s%s\n", e.placed ? "SUCCESS (placed)" : "not placed",
                e.spec.mode == ArmMode::kServoToTarget ? " by the scripted servo" : " by the policy");
  }
}

int Demo::run() {
  std::string err;
  std::printf(
      "pointact demo: the rig (EGL camera, stand-in VLM server, backbone, arm) and pointactd on loopback DDS "
      "domain %d\n",
      opt_.session.domain);
  if (!s_.start(opt_.session, "pointact-rig demo")) return 1;
  std::printf("camera: %s\n", s_.renderer->description().c_str());
  if (opt_.servo) {
    std::printf(
        "NOTE: --servo: the grasp episodes move the simulated arm with a scripted servo to the 3D target\n"
        "      pointactd grounded (for models without a skill); only the last episode executes the chunks.\n");
  } else {
    std::printf("policy: %s drives the arm in every episode (its chunks through the arm-side executor)\n",
                opt_.session.model.c_str());
  }
  const ArmMode grasp_mode = opt_.servo ? ArmMode::kServoToTarget : ArmMode::kFollowSetpoints;
  VlmRealism realistic;
  realistic.pixel_noise_px = 2.0;
  realistic.latency_s = 0.35;
  VlmRealism oracle;
  oracle.latency_s = 0.2;
  std::vector<EpisodeSpec> specs;
  specs.push_back({"grasp (realistic VLM: first reply malformed, 2 px noise)", "put the red cube on the plate",
                   "red cube", "plate", Eigen::Vector2d::Zero(), grasp_mode, 20, true, realistic});
  if (!opt_.short_run) {
    specs.push_back({"position perturbation (objects moved 6 cm, 8 cm)", "put the red cube on the plate", "red cube",
                     "plate", Eigen::Vector2d(-0.06, 0.08), grasp_mode, 20, false, oracle});
    specs.push_back({"task perturbation (same scene, new instruction)", "put the blue cylinder in the tray",
                     "blue cylinder", "tray", Eigen::Vector2d::Zero(), grasp_mode, 20, false, oracle});
  }
  specs.push_back({"policy chunks executed, then pointactd killed", "put the green box in the tray", "green box",
                   "tray", Eigen::Vector2d::Zero(), ArmMode::kFollowSetpoints, 20, false, oracle});
  specs.back().kill_pointactd_at_s = opt_.short_run ? 1.5 : 3.5;  // the last episode: pointactd is not restarted
  std::vector<EpisodeResult> results(specs.size());
  for (std::size_t i = 0; i < specs.size(); ++i) {
    if (!run_episode(specs[i], 100 + i, &results[i], &err)) {
      std::fprintf(stderr, "pointact-rig demo: %s\n", err.c_str());
      s_.pointactd.stop();
      return 1;
    }
    print(results[i]);
  }
  s_.stop();
  const double pointactd_wall_s =
      static_cast<double>((pointactd_killed_ns_ > 0 ? pointactd_killed_ns_ : core::monotonic_ns()) -
                          s_.pointactd_started_mono_ns) /
      1e9;
  std::printf("\npointactd: %.1f s of CPU over %.1f s (%.0f %% of one core), DDS Security %s\n", s_.pointactd.cpu_s,
              pointactd_wall_s, 100 * s_.pointactd.cpu_s / pointactd_wall_s,
              opt_.session.security.empty() ? "off" : ("on (" + opt_.session.security + ")").c_str());
  const std::string machine = RigSession::machine_description();
  if (!write_report_json(opt_.session.out + "/report.json", results, machine, s_.renderer->description(),
                         opt_.session.model, opt_.servo, &err) ||
      !write_contact_sheet(opt_.session.out + "/contact_sheet.png", results, &err)) {
    std::fprintf(stderr, "pointact-rig demo: %s\n", err.c_str());
    return 1;
  }
  std::printf("\nwrote %s/report.json, %s/contact_sheet.png, pointactd log %s/pointactd.log\n",
              opt_.session.out.c_str(), opt_.session.out.c_str(), opt_.session.out.c_str());
  if (opt_.check) {
    std::vector<std::string> fails;
    for (const EpisodeResult& e : results) {
      if (e.motion_chunks == 0) fails.push_back(e.spec.name + ": no motion chunks flowed");
      if (!e.seq_increasing) fails.push_back(e.spec.name + ": chunk seq did not increase");
      if (e.arm.ran && (e.arm.accepted == 0 || e.arm.setpoints == 0)) {
        fails.push_back(e.spec.name + ": the executor followed no chunk");
      }
      if (e.arm.killed_mono_ns > 0) {
        const arm::ExecutorConfig c = rig_executor_config();
        const double bound_ms = static_cast<double>(c.watchdog_ns) / 1e6 + 1e3 * arm::max_stop_time_s(c) + 150;
        if (e.arm.kill_to_hold_ms < 0 || e.arm.kill_to_hold_ms > bound_ms) {
          fails.push_back(e.spec.name + ": after pointactd's SIGKILL the arm did not hold within " +
                          std::to_string(static_cast<int>(bound_ms)) + " ms");
        }
      }
    }
    const EpisodeResult& g = results.front();
    // The scripted servo always grasps; whether the policy does is the evaluation's question (reported).
    if (opt_.servo && g.switch_time_s < 0) fails.push_back("grasp episode: no sub-goal switch");
    if (g.malformed_sent == 0 || g.motion_while_malformed != 0 || !g.malformed_reason_seen) {
      fails.push_back("grasp episode: malformed VLM reply not rejected without motion");
    }
    if (g.have_target && (g.target_m - g.truth_target_m).norm() > 0.02) {
      fails.push_back("grasp episode: target > 2 cm off");
    }
    for (const std::string& f : fails) std::printf("CHECK FAILED: %s\n", f.c_str());
    if (!fails.empty()) return 1;
    std::printf(
        "checks passed: chunks flowed with increasing seq,%s the malformed VLM reply gave no motion, the "
        "executor followed the chunks and held the arm after pointactd's SIGKILL\n",
        opt_.servo ? " the grasp episode switched sub-goal," : "");
  }
  return 0;
}

}  // namespace

int demo_main(const std::vector<std::string>& args) {
  Options o;
  const char* tool = "pointact-rig demo";
  for (std::size_t i = 0; i < args.size(); ++i) {
    if (args[i] == "--short") {
      o.short_run = true;
    } else if (args[i] == "--check") {
      o.check = true;
    } else if (args[i] == "--servo") {
      o.servo = true;
    } else if (!parse_session_option(tool, args, &i, &o.session)) {
      return 2;
    }
  }
  if (!finish_session_options(tool, &o.session)) return 2;
  return Demo(o).run();
}

}  // namespace pointact::rig
