// pointact-rig collect: demonstrations of the scripted expert for the demo policy (models/train/). Runs
// in simulated time in this process (no DDS, no pointactd): the rig's scene, EGL camera and arm, the
// oracle's pixels lifted through the rendered depth by pointactd's own lift, the sub-goal switched by
// pointactd's own rule, and the backbone's VL tokens from the rendered frame. Writes DIR/data.safetensors
// and DIR/meta.json (the format is documented in models/train/README.md).
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <map>
#include <string>
#include <vector>

#include "demo_types.h"
#include "pointact/core/cli.h"
#include "pointact/core/file_io.h"
#include "pointact/core/json_writer.h"
#include "pointact/kernels/ops.h"
#include "pointact/models/safetensors.h"
#include "pointact/pipeline/grounding.h"
#include "pointact/pipeline/pipeline.h"
#include "pointact/pipeline/subgoal.h"
#include "pointact/rig/arm_sim.h"
#include "pointact/rig/backbone_sim.h"
#include "pointact/rig/episode_setup.h"
#include "pointact/rig/expert.h"
#include "pointact/rig/oracle.h"
#include "pointact/rig/renderer.h"
#include "pointact/sensors/png_io.h"
#include "rig_tool.h"

namespace pointact::rig {

namespace {

constexpr double kPhysicsDt = 0.01;  // 100 Hz simulation
constexpr int kPhysicsPerTick = 10;  // 10 Hz control, as the rig's pointactd
constexpr int kStateDim = 8, kActionDim = 7;
constexpr int kImageW = 640, kImageH = 480;  // the rig camera (D435 colour)

struct Options {
  std::string out;
  int episodes = 150;
  Condition condition = Condition::kInDistribution;
  std::uint64_t seed = 1;
  int horizon = 8;
  double max_s = 30;
  bool save_depth = false;
  BackboneConfig backbone;
};

/// The dataset being built: per step, per distinct VL frame, per episode.
struct Dataset {
  int tokens = 0, width = 0, horizon = 0;
  std::vector<float> state, action, displacement, target, placement, tcp;
  std::vector<std::int8_t> subgoal;
  std::vector<std::int32_t> episode_index, frame_index, vl_frame;
  std::vector<float> vl;
  std::vector<std::int8_t> image_mask, attention_mask;
  std::vector<float> grounding_uv;  ///< per episode: target u, v, placement u, v (normalised 0..1000)
  int frames = 0, steps = 0;
};

struct EpisodeOutcome {
  bool ok = false;
  std::string why;  ///< why it was not kept
  int steps = 0;
  double duration_s = 0, object_to_placement_mm = -1;
  std::vector<std::uint16_t> grounding_depth_mm;  ///< the frame the grounding was lifted through (--save-depth)
};

EpisodeOutcome run_episode(const Options& o, int index, Renderer* renderer, Dataset* ds, std::string* fatal) {
  EpisodeOutcome out;
  const EpisodeSetup setup = sample_episode(o.condition, o.seed + static_cast<std::uint64_t>(index));
  Scene scene = make_episode_scene(setup);
  const int obj = scene.find(setup.task.object), place = scene.find(setup.task.placement);
  const std::string instruction = setup.task.instruction();
  const geometry::Calibration calib = ground_truth_calibration(scene);
  RgbdFrame frame;
  if (!renderer->render(scene, &frame, fatal)) return out;
  // The oracle VLM's pixels, as the Qwen3-VL reply carries them (integers on 0..1000), lifted by pointactd's
  // lift through this frame's depth.
  PixelPoint tp, pp;
  if (!oracle_target_pixel(frame, scene.bodies[static_cast<std::size_t>(obj)].instance_id, &tp) ||
      !oracle_region_pixel(scene, scene.bodies[static_cast<std::size_t>(place)], &pp)) {
    out.why = "target or placement not visible";
    return out;
  }
  const int w = frame.width, h = frame.height;
  const double uv[2][2] = {{std::round(pixel_to_normalized(tp.u, w)), std::round(pixel_to_normalized(tp.v, h))},
                           {std::round(pixel_to_normalized(pp.u, w)), std::round(pixel_to_normalized(pp.v, h))}};
  const pipeline::PipelineConfig pcfg;
  double p_target[3], p_place[3];
  for (int k = 0; k < 2; ++k) {
    const pipeline::GroundingVerdict v =
        pipeline::lift_grounding_point(uv[k], pipeline::CoordMode::kNormalized1000, k == 0 ? "target" : "placement", 0,
                                       frame.depth_mm.data(), calib, pcfg.depth, k == 0 ? p_target : p_place);
    if (v.reason != 0) {
      out.why = v.detail;
      return out;
    }
  }
  if (o.save_depth) out.grounding_depth_mm = frame.depth_mm;  // written once kept, by the kept index
  const Eigen::Vector3d target_m(p_target[0], p_target[1], p_target[2]), place_m(p_place[0], p_place[1], p_place[2]);
  ScriptedExpert expert(ExpertConfig{}, target_m, place_m, setup.start_p_m, scene.T_base_cam.translation());
  ArmSim arm(ArmConfig{}, setup.start_p_m);
  arm.set_mode(ArmMode::kFollowSetpoints);
  pipeline::SubgoalTracker tracker(rig_subgoal_config());
  tracker.reset(static_cast<std::uint64_t>(index) + 1);

  // Per tick: the pose and the expert's gripper command (the labels are built from them afterwards).
  std::vector<Eigen::Vector3d> tick_p;
  std::vector<double> tick_width_cmd;
  const std::size_t L = static_cast<std::size_t>(ds->tokens), W = static_cast<std::size_t>(ds->width);
  std::vector<float> tokens(L * W);
  std::vector<std::uint8_t> im(L), am(L);
  Eigen::Vector3d rendered_obj = scene.bodies[static_cast<std::size_t>(obj)].T_base_body.translation();
  bool need_frame = true;
  double t = 0;
  for (int tick = 0;; ++tick) {
    // Observation of this tick.
    msgs::RobotState st{};
    arm.fill_state(&st);
    const pipeline::SubgoalEvent ev = tracker.update(st.finger_width_m[0] + st.finger_width_m[1], st.tcp_position_m[2]);
    (void)ev;
    const Eigen::Vector3d tcp(st.tcp_position_m[0], st.tcp_position_m[1], st.tcp_position_m[2]);
    const bool placing = tracker.active() == pipeline::Subgoal::kTransportToPlacement;
    const Eigen::Vector3d d = (placing ? place_m : target_m) - tcp;
    const Eigen::Vector3d obj_now = scene.bodies[static_cast<std::size_t>(obj)].T_base_body.translation();
    if ((obj_now - rendered_obj).norm() > 1e-9) {
      if (!renderer->render(scene, &frame, fatal)) return out;
      rendered_obj = obj_now;
      need_frame = true;
    }
    if (need_frame) {
      // A new distinct frame: its VL tokens (the backbone's code path), padded to the dataset's count.
      std::fill(tokens.begin(), tokens.end(), 0.0f);
      std::fill(im.begin(), im.end(), 0);
      std::fill(am.begin(), am.end(), 0);
      compute_vl_tokens(o.backbone, frame.rgb.data(), w, h, instruction, tokens.data(), im.data(), am.data());
      ds->vl.insert(ds->vl.end(), tokens.begin(), tokens.end());
      ds->image_mask.insert(ds->image_mask.end(), im.begin(), im.end());
      ds->attention_mask.insert(ds->attention_mask.end(), am.begin(), am.end());
      ++ds->frames;
      need_frame = false;
    }
    const double raw[kStateDim] = {st.tcp_position_m[0], st.tcp_position_m[1], st.tcp_position_m[2],
                                   st.tcp_rotvec_rad[0], st.tcp_rotvec_rad[1], st.tcp_rotvec_rad[2],
                                   st.finger_width_m[0], st.finger_width_m[1]};
    for (double v : raw) ds->state.push_back(static_cast<float>(v));
    for (int k = 0; k < 3; ++k) {
      ds->displacement.push_back(static_cast<float>(d[k]));
      ds->target.push_back(static_cast<float>(target_m[k]));
      ds->placement.push_back(static_cast<float>(place_m[k]));
      ds->tcp.push_back(static_cast<float>(tcp[k]));
    }
    ds->subgoal.push_back(placing ? 1 : 0);
    ds->episode_index.push_back(index);
    ds->frame_index.push_back(tick);
    ds->vl_frame.push_back(ds->frames - 1);
    tick_p.push_back(tcp);
    tick_width_cmd.push_back(expert.width_cmd_m());
    if (expert.done() || t >= o.max_s) break;
    for (int i = 0; i < kPhysicsPerTick; ++i) {
      expert.step(kPhysicsDt);
      arm::Setpoint sp;
      for (int k = 0; k < 3; ++k) sp.p_base_m[k] = expert.p_cmd_m()[k];
      sp.gripper_width_m = expert.width_cmd_m();
      arm.command(sp);
      t += kPhysicsDt;
      arm.step(t, kPhysicsDt, &scene);
    }
  }
  // Labels, method.md §3: step k of the chunk observed at tick i is the pose at tick i + k + 1 relative to
  // the pose at tick i (position in the TCP frame, which stays aligned with the base here; rotation vector
  // zero), then the absolute gripper width commanded then. Past the end: the last pose held.
  const int n = static_cast<int>(tick_p.size());
  for (int i = 0; i < n; ++i) {
    for (int k = 0; k < o.horizon; ++k) {
      const int j = std::min(i + k + 1, n - 1);
      const Eigen::Vector3d rel = tick_p[static_cast<std::size_t>(j)] - tick_p[static_cast<std::size_t>(i)];
      const float a[kActionDim] = {static_cast<float>(rel.x()),
                                   static_cast<float>(rel.y()),
                                   static_cast<float>(rel.z()),
                                   0.0f,
                                   0.0f,
                                   0.0f,
                                   static_cast<float>(tick_width_cmd[static_cast<std::size_t>(j)])};
      ds->action.insert(ds->action.end(), a, a + kActionDim);
    }
  }
  for (int k = 0; k < 2; ++k)
    ds->grounding_uv.insert(ds->grounding_uv.end(), {static_cast<float>(uv[k][0]), static_cast<float>(uv[k][1])});
  const PlacementCheck pc = check_placement(scene, obj, place, arm.carried());
  out.object_to_placement_mm = 1e3 * pc.error_m;
  out.steps = n;
  out.duration_s = t;
  ds->steps += n;
  if (!expert.done()) {
    out.why = "the expert did not finish in time";
  } else if (!pc.placed) {
    char why[160];
    std::snprintf(why, sizeof why, "the expert missed the placement (%s, %.0f mm from its centre)",
                  arm.carried() >= 0 ? "still held" : (pc.resting ? "resting on it" : "not resting on it"),
                  out.object_to_placement_mm);
    out.why = why;
  } else {
    out.ok = true;
  }
  return out;
}

/// Drops the steps (and frames) of the last episode: a failed demonstration is not kept.
void drop_last_episode(Dataset* ds, std::size_t steps_before, int frames_before, std::size_t uv_before) {
  const std::size_t L = static_cast<std::size_t>(ds->tokens), W = static_cast<std::size_t>(ds->width);
  ds->steps = static_cast<int>(steps_before);
  ds->state.resize(steps_before * kStateDim);
  ds->action.resize(steps_before * static_cast<std::size_t>(ds->horizon) * kActionDim);
  for (auto* v : {&ds->displacement, &ds->target, &ds->placement, &ds->tcp}) v->resize(steps_before * 3);
  ds->subgoal.resize(steps_before);
  ds->episode_index.resize(steps_before);
  ds->frame_index.resize(steps_before);
  ds->vl_frame.resize(steps_before);
  ds->frames = frames_before;
  ds->vl.resize(static_cast<std::size_t>(frames_before) * L * W);
  ds->image_mask.resize(static_cast<std::size_t>(frames_before) * L);
  ds->attention_mask.resize(static_cast<std::size_t>(frames_before) * L);
  ds->grounding_uv.resize(uv_before);
}

int usage_error(const char* msg) {
  std::fprintf(stderr, "pointact-rig collect: %s (see pointact-rig --help)\n", msg);
  return 2;
}

}  // namespace

int collect_main(const std::vector<std::string>& args) {
  const char* tool = "pointact-rig collect";
  Options o;
  for (std::size_t i = 0; i < args.size(); ++i) {
    const std::string& a = args[i];
    if (a == "--save-depth") {
      o.save_depth = true;
      continue;
    }
    if (i + 1 >= args.size()) return usage_error(("missing value after " + a).c_str());
    const std::string& v = args[++i];
    if (a == "--out") {
      o.out = v;
    } else if (a == "--episodes") {
      o.episodes = static_cast<int>(core::int_arg(tool, "--episodes", v, 1, 100000));
    } else if (a == "--seed") {
      o.seed = static_cast<std::uint64_t>(core::int_arg(tool, "--seed", v, 0, 1LL << 40));
    } else if (a == "--horizon") {
      o.horizon = static_cast<int>(core::int_arg(tool, "--horizon", v, 1, 64));
    } else if (a == "--max-s") {
      o.max_s = core::number_arg(tool, "--max-s", v, 1, 600);
    } else if (a == "--vl-width") {
      o.backbone.width = static_cast<int>(core::int_arg(tool, "--vl-width", v, 1, 4096));
    } else if (a == "--condition") {
      if (!parse_condition(v, &o.condition)) {
        return usage_error(("--condition must be in_distribution, position or task, not '" + v + "'").c_str());
      }
    } else {
      return usage_error(("unknown option " + a).c_str());
    }
  }
  if (o.out.empty()) return usage_error("--out DIR is required");
  std::error_code ec;
  std::filesystem::create_directories(o.out, ec);
  if (ec) {
    std::fprintf(stderr, "%s: cannot create %s: %s\n", tool, o.out.c_str(), ec.message().c_str());
    return 1;
  }
  std::string err;
  std::unique_ptr<Renderer> renderer = Renderer::create(kImageW, kImageH, &err);
  if (!renderer) {
    std::fprintf(stderr, "%s: renderer: %s\n", tool, err.c_str());
    return 1;
  }
  Dataset ds;
  ds.width = o.backbone.width;
  ds.tokens = o.backbone.grid_cols * o.backbone.grid_rows + o.backbone.max_text_tokens;
  ds.horizon = o.horizon;
  std::printf("%s: %d episodes (%s, seeds %llu..), horizon %d, %d VL tokens of %d, into %s\n", tool, o.episodes,
              to_string(o.condition), static_cast<unsigned long long>(o.seed), o.horizon, ds.tokens, ds.width,
              o.out.c_str());
  struct Kept {
    long long seed, from;
    std::string task;
    int task_index, length;
    double duration_s, error_mm;
  };
  std::vector<Kept> kept_episodes;
  int kept = 0, dropped = 0;
  std::map<std::string, int> task_index;
  std::vector<std::string> tasks;
  for (int e = 0; e < o.episodes; ++e) {
    const std::size_t steps_before = static_cast<std::size_t>(ds.steps), uv_before = ds.grounding_uv.size();
    const int frames_before = ds.frames;
    const EpisodeOutcome r = run_episode(o, e, renderer.get(), &ds, &err);
    if (!err.empty()) {
      std::fprintf(stderr, "%s: episode %d: %s\n", tool, e, err.c_str());
      return 1;
    }
    const EpisodeSetup setup = sample_episode(o.condition, o.seed + static_cast<std::uint64_t>(e));
    if (!r.ok) {
      ++dropped;
      std::printf("  episode %d (%s): not kept: %s\n", e, setup.task.instruction().c_str(), r.why.c_str());
      if (static_cast<std::size_t>(ds.steps) > steps_before || ds.frames > frames_before) {
        drop_last_episode(&ds, steps_before, frames_before, uv_before);
      }
      continue;
    }
    const std::string instr = setup.task.instruction();
    if (task_index.count(instr) == 0) {
      task_index[instr] = static_cast<int>(tasks.size());
      tasks.push_back(instr);
    }
    // Renumber this episode's steps to the kept episodes' index (LeRobot's episode_index).
    for (std::size_t s = steps_before; s < static_cast<std::size_t>(ds.steps); ++s) ds.episode_index[s] = kept;
    if (o.save_depth) {
      char name[64];
      std::snprintf(name, sizeof name, "/depth_%05d.png", kept);  // the dataset's episode_index
      const Status st = sensors::write_png_z16(o.out + name, kImageW, kImageH, r.grounding_depth_mm.data());
      if (!st.is_ok()) {
        std::fprintf(stderr, "%s: %s\n", tool, st.message());
        return 1;
      }
    }
    kept_episodes.push_back({static_cast<long long>(setup.seed), static_cast<long long>(steps_before), instr,
                             task_index[instr], r.steps, r.duration_s, r.object_to_placement_mm});
    ++kept;
    if (kept % 10 == 0 || e + 1 == o.episodes) {
      std::printf("  %d / %d episodes (%d kept, %d steps, %d distinct frames)\n", e + 1, o.episodes, kept, ds.steps,
                  ds.frames);
      std::fflush(stdout);
    }
  }
  if (kept == 0) {
    std::fprintf(stderr, "%s: no episode was kept\n", tool);
    return 1;
  }
  using models::DType;
  const auto N = static_cast<std::int64_t>(ds.steps), F = static_cast<std::int64_t>(ds.frames);
  const auto L = static_cast<std::int64_t>(ds.tokens), W = static_cast<std::int64_t>(ds.width);
  const auto H = static_cast<std::int64_t>(ds.horizon), E = static_cast<std::int64_t>(kept);
  const std::vector<models::TensorToWrite> t = {
      {"observation.state", DType::kF32, {N, kStateDim}, ds.state.data()},
      {"action", DType::kF32, {N, H, kActionDim}, ds.action.data()},
      {"displacement", DType::kF32, {N, 3}, ds.displacement.data()},
      {"target_point", DType::kF32, {N, 3}, ds.target.data()},
      {"placement_point", DType::kF32, {N, 3}, ds.placement.data()},
      {"gripper_point", DType::kF32, {N, 3}, ds.tcp.data()},
      {"subgoal", DType::kI8, {N}, ds.subgoal.data()},
      {"episode_index", DType::kI32, {N}, ds.episode_index.data()},
      {"frame_index", DType::kI32, {N}, ds.frame_index.data()},
      {"vl_frame", DType::kI32, {N}, ds.vl_frame.data()},
      {"vl_features", DType::kF32, {F, L, W}, ds.vl.data()},
      {"image_mask", DType::kI8, {F, L}, ds.image_mask.data()},
      {"attention_mask", DType::kI8, {F, L}, ds.attention_mask.data()},
      {"grounding_uv", DType::kF32, {E, 2, 2}, ds.grounding_uv.data()},
  };
  err = models::write_safetensors(o.out + "/data.safetensors", t, {{"format", "pointact-demos-1"}});
  if (!err.empty()) {
    std::fprintf(stderr, "%s: %s\n", tool, err.c_str());
    return 1;
  }
  core::JsonWriter meta;
  meta.begin_object()
      .str("format", "pointact-demos-1")
      .str("robot_type", "pointact-rig kinematic arm")
      .integer("fps", 10)
      .integer("horizon", ds.horizon)
      .str("condition", to_string(o.condition))
      .integer("seed", static_cast<long long>(o.seed))
      .integer("total_episodes", kept)
      .integer("dropped_episodes", dropped)
      .integer("total_frames", ds.steps)
      .integer("distinct_vl_frames", ds.frames);
  meta.begin_array("state_names");
  for (const char* n :
       {"tcp_x_m", "tcp_y_m", "tcp_z_m", "tcp_rx_rad", "tcp_ry_rad", "tcp_rz_rad", "finger_left_m", "finger_right_m"}) {
    meta.str(nullptr, n);
  }
  meta.end_array().begin_array("action_names");
  for (const char* n : {"dx_m", "dy_m", "dz_m", "drx_rad", "dry_rad", "drz_rad", "gripper_width_m"})
    meta.str(nullptr, n);
  meta.end_array()
      .begin_object("backbone")
      .integer("width", o.backbone.width)
      .integer("grid_cols", o.backbone.grid_cols)
      .integer("grid_rows", o.backbone.grid_rows)
      .integer("max_text_tokens", o.backbone.max_text_tokens)
      .integer("tokens", ds.tokens)
      .end_object();
  meta.begin_array("tasks");
  for (const std::string& s : tasks) meta.str(nullptr, s);
  meta.end_array().begin_array("episodes");
  for (std::size_t k = 0; k < kept_episodes.size(); ++k) {
    const Kept& r = kept_episodes[k];
    meta.begin_object()
        .integer("episode_index", static_cast<long long>(k))
        .integer("seed", r.seed)
        .str("task", r.task)
        .integer("task_index", r.task_index)
        .integer("from", r.from)
        .integer("length", r.length)
        .num("duration_s", r.duration_s)
        .num("object_to_placement_mm", r.error_mm)
        .end_object();
  }
  meta.end_array().end_object();
  const Status st = core::write_text_file(o.out + "/meta.json", meta.text() + "\n");
  if (!st.is_ok()) {
    std::fprintf(stderr, "%s: %s\n", tool, st.message());
    return 1;
  }
  std::printf("%s: kept %d of %d episodes (%d steps, %d distinct VL frames); wrote %s/data.safetensors, meta.json\n",
              tool, kept, o.episodes, ds.steps, ds.frames, o.out.c_str());
  return 0;
}

}  // namespace pointact::rig
