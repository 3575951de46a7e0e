#include <gtest/gtest.h>

#include <algorithm>
#include <chrono>
#include <cmath>

#include "pointact/geometry/camera_fixtures.h"
#include "pointact/geometry/lift.h"
#include "pointact/rig/arm_sim.h"
#include "pointact/rig/backbone_sim.h"
#include "pointact/rig/episode_setup.h"
#include "pointact/rig/expert.h"
#include "pointact/rig/oracle.h"
#include "pointact/rig/renderer.h"
#include "pointact/rig/scene.h"

namespace pointact::rig {
namespace {

std::unique_ptr<Renderer> make_renderer() {
  std::string err;
  auto r = Renderer::create(640, 480, &err);
  EXPECT_TRUE(r) << err;
  return r;
}

TEST(Rig, RendersHeadlessAndEveryBodyIsVisible) {
  auto r = make_renderer();
  ASSERT_TRUE(r);
  Scene s = make_tabletop_scene();
  RgbdFrame f;
  std::string err;
  ASSERT_TRUE(r->render(s, &f, &err)) << err;
  ASSERT_EQ(f.rgb.size(), 640u * 480 * 3);
  for (const Body& b : s.bodies) {
    if (b.instance_id == 0) continue;
    int n = 0;
    for (std::uint8_t m : f.mask) n += m == b.instance_id;
    EXPECT_GT(n, 100) << b.name << " covers " << n << " pixels";
  }
  const auto t0 = std::chrono::steady_clock::now();
  for (int i = 0; i < 30; ++i) r->render(s, &f, &err);
  const double fps = 30 / std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  std::printf("render 640x480 colour+depth+mask: %.1f frames/s on %s\n", fps, r->description().c_str());
}

TEST(Rig, RenderedDepthMatchesTheAnalyticSurface) {
  auto r = make_renderer();
  ASSERT_TRUE(r);
  Scene s = make_tabletop_scene();
  RgbdFrame f;
  std::string err;
  ASSERT_TRUE(r->render(s, &f, &err)) << err;
  // Every 7th pixel: rendered z16 within 1 mm (0.5 mm rounding + raster precision) of the ray-cast
  // surface and the mask naming the body the ray hits; only pixels on a silhouette (polygonised
  // cylinders, edges) may disagree, and they must be rare.
  int hits = 0, misses = 0, bad = 0;
  for (int v = 0; v < 480; v += 7) {
    for (int u = 0; u < 640; u += 7) {
      Eigen::Vector3d p;
      int idx = -1;
      const std::uint16_t rendered = f.depth_mm[static_cast<std::size_t>(v) * 640 + u];
      if (!raycast(s, u, v, &p, &idx)) {
        ++misses;
        bad += rendered != 0;
        continue;
      }
      ++hits;
      const double z_mm = 1e3 * (s.T_base_cam.inverse() * p).z();
      if (std::fabs(rendered - z_mm) > 1.0 ||
          f.mask[static_cast<std::size_t>(v) * 640 + u] != s.bodies[static_cast<std::size_t>(idx)].instance_id) {
        ++bad;
      }
    }
  }
  EXPECT_GT(hits, 3000);
  EXPECT_GT(misses, 100);  // the background above the table
  EXPECT_LT(bad, (hits + misses) / 200) << bad << " of " << hits + misses << " pixels disagree";
}

// Issue 6: lifting the oracle pixel through the rendered depth with the rendered intrinsics and
// extrinsic lands within 2 mm of the true surface point, for every object and region.
TEST(Rig, OracleGroundingLiftsWithin2mmOfTheTrueSurfaceForEveryBody) {
  auto r = make_renderer();
  ASSERT_TRUE(r);
  for (const Eigen::Vector2d& shift : {Eigen::Vector2d(0, 0), Eigen::Vector2d(-0.06, 0.08)}) {
    Scene s = make_tabletop_scene(shift);
    RgbdFrame f;
    std::string err;
    ASSERT_TRUE(r->render(s, &f, &err)) << err;
    const geometry::DepthImageView view{f.depth_mm.data(), 640, 480, 640, 0.001};
    for (const Body& b : s.bodies) {
      if (!b.graspable && !b.region) continue;
      PixelPoint px;
      if (b.graspable) {
        ASSERT_TRUE(oracle_target_pixel(f, b.instance_id, &px)) << b.name;
      } else {
        ASSERT_TRUE(oracle_region_pixel(s, b, &px)) << b.name;
        px.u = std::round(px.u);
        px.v = std::round(px.v);
      }
      geometry::LiftResult lr;
      geometry::RobustDepthParams rdp;
      rdp.window_px = 3;  // noise-free depth: a small window keeps curved surfaces (cylinders) exact
      ASSERT_EQ(geometry::lift({px.u, px.v}, view, s.color, s.T_base_cam, rdp, &lr), geometry::GeomStatus::kOk)
          << b.name;
      Eigen::Vector3d truth;
      int idx = -1;
      ASSERT_TRUE(raycast(s, px.u, px.v, &truth, &idx));
      EXPECT_EQ(s.bodies[static_cast<std::size_t>(idx)].name, b.name);
      EXPECT_LT((lr.p_base_m - truth).norm(), 0.002) << b.name << ": " << 1e3 * (lr.p_base_m - truth).norm() << " mm";
      std::printf("%-14s pixel (%.0f, %.0f): lifted %.2f mm from the true surface\n", b.name.c_str(), px.u, px.v,
                  1e3 * (lr.p_base_m - truth).norm());
    }
  }
}

TEST(Rig, DepthNoiseRmsMatchesTheFormulaAtHalfOneAndTwoMetres) {
  auto r = make_renderer();
  ASSERT_TRUE(r);
  for (double z : {0.5, 1.0, 2.0}) {
    Scene s;
    s.color = geometry::d435_color_640x480(geometry::DistortionModel::kInverseBrownConrady);
    s.T_base_cam = geometry::Isometry3d::Identity();  // camera = base; a wall facing it at z
    Body wall;
    wall.name = "wall";
    wall.size_m = Eigen::Vector3d(10, 10, 0.01);
    wall.T_base_body = geometry::make_transform(Eigen::Matrix3d::Identity(), Eigen::Vector3d(0, 0, z + 0.005));
    s.bodies.push_back(wall);
    RgbdFrame f;
    std::string err;
    ASSERT_TRUE(r->render(s, &f, &err)) << err;
    const RgbdFrame clean = f;
    DepthNoise n;
    apply_depth_noise(n, 42, &f);
    double se = 0;
    int count = 0;
    for (std::size_t i = 0; i < f.depth_mm.size(); ++i) {
      const double e = static_cast<double>(f.depth_mm[i]) - clean.depth_mm[i];
      se += e * e;
      ++count;
    }
    const double rms = std::sqrt(se / count), expect = depth_noise_rms_mm(n, 1e3 * z);
    std::printf("depth noise at %.1f m: measured RMS %.2f mm, formula %.2f mm\n", z, rms, expect);
    EXPECT_NEAR(rms, expect, 0.2 * expect) << z;
  }
}

TEST(Rig, NoiseIsDeterministicForASeedAndHolesAreZero) {
  RgbdFrame a;
  a.width = 64, a.height = 48;
  a.depth_mm.assign(64 * 48, 1000);
  RgbdFrame b = a, c = a;
  DepthNoise n;
  n.hole_fraction = 0.2;
  apply_depth_noise(n, 7, &a);
  apply_depth_noise(n, 7, &b);
  apply_depth_noise(n, 8, &c);
  EXPECT_EQ(a.depth_mm, b.depth_mm);
  EXPECT_NE(a.depth_mm, c.depth_mm);
  int holes = 0;
  for (auto d : a.depth_mm) holes += d == 0;
  EXPECT_NEAR(holes / (64.0 * 48), 0.2, 0.05);
}

// The rig's arm follows the arm-side executor, driven here on a synthetic clock at 500 Hz.
struct ExecutedArm {
  static constexpr std::int64_t kWall0 = 1'800'000'000'000'000'000LL, kMono0 = 1'000'000'000;
  arm::Executor ex;
  ArmSim* sim;
  Scene* scene;
  explicit ExecutedArm(ArmSim* a, Scene* s, double max_step_m = 0.05) : sim(a), scene(s) {
    arm::ExecutorConfig c;
    c.envelope.max_step_translation_m = max_step_m;
    c.watchdog_ns = 2'000'000'000;  // one chunk per test phase, not a stream
    EXPECT_TRUE(arm::Executor::create(c, &ex).is_ok());
    msgs::RobotState st{};
    sim->fill_state(&st);
    ex.set_measured(st.tcp_position_m, st.tcp_rotvec_rad, st.finger_width_m[0] + st.finger_width_m[1]);
  }
  static arm::TimePoint at(double t_s) {
    const auto ns = static_cast<std::int64_t>(t_s * 1e9);
    return {kWall0 + ns, kMono0 + ns};
  }
  /// A chunk observed at t_s with the arm's current pose as its reference.
  void send(msgs::ActionChunk* c, double t_s, std::uint64_t seq) {
    msgs::RobotState st{};
    sim->fill_state(&st);
    std::copy(st.tcp_position_m, st.tcp_position_m + 3, c->reference_position_m);
    std::copy(st.tcp_rotvec_rad, st.tcp_rotvec_rad + 3, c->reference_rotvec_rad);
    c->reference_valid = 1;
    c->seq = seq;
    c->observation_stamp_ns = at(t_s).wall_ns;
    c->valid_until_ns = 0;  // the whole horizon
    ASSERT_EQ(ex.on_chunk(*c, at(t_s)), arm::ExecEvent::kNone);
  }
  void run(double t0_s, double t1_s) {
    arm::Setpoint sp;
    for (double t = t0_s; t < t1_s; t += 0.002) {
      if (ex.next(at(t), &sp)) sim->command(sp);
      sim->step(t, 0.002, scene);
    }
  }
};

msgs::ActionChunk motion_chunk(int horizon, float dt_s) {
  msgs::ActionChunk c{};
  c.kind = static_cast<std::uint8_t>(msgs::ChunkKind::kMotion);
  c.horizon = static_cast<std::uint16_t>(horizon);
  c.action_dim = 7;
  c.dt_s = dt_s;
  return c;
}

TEST(Rig, ArmExecutesChunksAsRelativeTransformsFromTheReferencePose) {
  Scene s = make_tabletop_scene();
  ArmSim arm(ArmConfig{}, Eigen::Vector3d(0.4, 0, 0.3));
  // EE yawed 90°: its x axis is base +y.
  const Eigen::Quaterniond yaw(Eigen::AngleAxisd(M_PI / 2, Eigen::Vector3d::UnitZ()));
  arm::Setpoint start;
  start.p_base_m[0] = 0.4, start.p_base_m[2] = 0.3;
  start.q_base_xyzw[0] = yaw.x(), start.q_base_xyzw[1] = yaw.y(), start.q_base_xyzw[2] = yaw.z(),
  start.q_base_xyzw[3] = yaw.w();
  start.gripper_width_m = 0.08;
  arm.command(start);
  arm.step(0, 0.002, &s);
  ExecutedArm ex(&arm, &s);
  msgs::ActionChunk c = motion_chunk(2, 0.5f);
  const float step0[7] = {0.02f, 0, 0, 0, 0, 0, 0.08f}, step1[7] = {0.05f, 0, -0.01f, 0, 0, 0.3f, 0.03f};
  std::copy(step0, step0 + 7, c.actions);
  std::copy(step1, step1 + 7, c.actions + 7);
  ex.send(&c, 0.0, 1);
  ex.run(0.0, 0.998);  // the chunk's validity ends at 1.0 s
  // Last step: p = p_ref + R_ref · (0.05, 0, −0.01) = (0.4, 0.05, 0.29); width 0.03. Within 0.5 mm:
  // 2 ms before the step's time, with the setpoint one 2 ms tick behind.
  EXPECT_NEAR(arm.position().x(), 0.4, 5e-4);
  EXPECT_NEAR(arm.position().y(), 0.05, 5e-4);
  EXPECT_NEAR(arm.position().z(), 0.29, 5e-4);
  EXPECT_NEAR(arm.width(), 0.03, 5e-4);
  msgs::RobotState st{};
  arm.fill_state(&st);
  EXPECT_NEAR(st.tcp_rotvec_rad[2], M_PI / 2 + 0.3, 5e-3);  // rotations composed in SO(3)
  // Past its validity nothing of the chunk runs: the executor decelerates and holds near the last step.
  ex.run(0.998, 1.5);
  EXPECT_EQ(ex.ex.state(), arm::ExecState::kHolding);
  EXPECT_EQ(ex.ex.last_stop(), arm::ExecEvent::kChunkExpired);
  EXPECT_NEAR(arm.position().y(), 0.05, 1e-3);
}

TEST(Rig, ArmCarriesABodyItClosesOn) {
  Scene s = make_tabletop_scene();
  const int cube = s.find("red cube");
  const Eigen::Vector3d c0 = s.bodies[static_cast<std::size_t>(cube)].T_base_body.translation();
  ArmSim arm(ArmConfig{}, c0 + Eigen::Vector3d(0, 0, 0.005));
  ExecutedArm ex(&arm, &s, 0.2);
  msgs::ActionChunk c = motion_chunk(1, 1.0f);
  c.actions[6] = 0.0f;  // close
  ex.send(&c, 0.0, 1);
  ex.run(0.0, 1.0);
  ASSERT_EQ(arm.carried(), cube);
  EXPECT_NEAR(arm.width(), 0.05, 1e-9);  // fingers stop on the 5 cm cube
  c.actions[2] = 0.1f;                   // lift 10 cm in 1 s, still closed
  ex.send(&c, 1.0, 2);
  ex.run(1.0, 1.998);
  EXPECT_NEAR(s.bodies[static_cast<std::size_t>(cube)].T_base_body.translation().z(), c0.z() + 0.1, 1e-3);
}

// The backbone's VL tokens: deterministic, image tokens from the frame, one fixed embedding per word.
TEST(Backbone, TokensAreDeterministicAndWordsAreFixedEmbeddings) {
  auto r = make_renderer();
  ASSERT_TRUE(r);
  RgbdFrame f;
  std::string err;
  ASSERT_TRUE(r->render(make_tabletop_scene(), &f, &err)) << err;
  const BackboneConfig c;
  const int image_tokens = c.grid_cols * c.grid_rows;
  const std::string a = "put the red cube on the plate", b = "put the plate on the red cube";
  ASSERT_EQ(vl_token_count(c, a), image_tokens + 7);
  std::vector<float> ta(static_cast<std::size_t>(vl_token_count(c, a) * c.width)), ta2(ta.size()), tb(ta.size());
  std::vector<std::uint8_t> im(64), am(64);
  compute_vl_tokens(c, f.rgb.data(), f.width, f.height, a, ta.data(), im.data(), am.data());
  EXPECT_EQ(std::count(im.begin(), im.begin() + vl_token_count(c, a), 1), image_tokens);
  EXPECT_EQ(std::count(am.begin(), am.begin() + vl_token_count(c, a), 1), vl_token_count(c, a));
  compute_vl_tokens(c, f.rgb.data(), f.width, f.height, a, ta2.data(), im.data(), am.data());
  EXPECT_EQ(ta, ta2);
  compute_vl_tokens(c, f.rgb.data(), f.width, f.height, b, tb.data(), im.data(), am.data());
  const auto token = [&](const std::vector<float>& t, int i) {
    return std::vector<float>(t.begin() + i * c.width, t.begin() + (i + 1) * c.width);
  };
  for (int i = 0; i < image_tokens; ++i) EXPECT_EQ(token(ta, i), token(tb, i)) << "image token " << i;
  // "put the red cube on the plate" vs "put the plate on the red cube": the same words, moved.
  EXPECT_EQ(token(ta, image_tokens + 2), token(tb, image_tokens + 5));  // "red"
  EXPECT_EQ(token(ta, image_tokens + 6), token(tb, image_tokens + 2));  // "plate"
  EXPECT_NE(token(ta, image_tokens + 2), token(ta, image_tokens + 3));  // "red" is not "cube"
}

TEST(Backbone, ImageTokensChangeWhereAnObjectMoves) {
  auto r = make_renderer();
  ASSERT_TRUE(r);
  Scene s = make_tabletop_scene();
  RgbdFrame f0, f1;
  std::string err;
  ASSERT_TRUE(r->render(s, &f0, &err)) << err;
  s.bodies[static_cast<std::size_t>(s.find("red cube"))].T_base_body.translation() += Eigen::Vector3d(0, -0.1, 0);
  ASSERT_TRUE(r->render(s, &f1, &err)) << err;
  const BackboneConfig c;
  const int n = vl_token_count(c, "put it");
  std::vector<float> t0(static_cast<std::size_t>(n * c.width)), t1(t0.size());
  std::vector<std::uint8_t> im(64), am(64);
  compute_vl_tokens(c, f0.rgb.data(), f0.width, f0.height, "put it", t0.data(), im.data(), am.data());
  compute_vl_tokens(c, f1.rgb.data(), f1.width, f1.height, "put it", t1.data(), im.data(), am.data());
  int changed = 0;
  for (int i = 0; i < c.grid_cols * c.grid_rows; ++i) {
    changed += !std::equal(t0.begin() + i * c.width, t0.begin() + (i + 1) * c.width, t1.begin() + i * c.width);
  }
  EXPECT_GE(changed, 1);
  EXPECT_LE(changed, 6) << "a 5 cm cube moved 10 cm covers a few patches, not the image";
  msgs::VlFeatures msg{};
  EXPECT_FALSE(make_vl_features(c, nullptr, 640, 480, "put it", 1, 1, &msg)) << "no frame, no sample";
  ASSERT_TRUE(make_vl_features(c, f0.rgb.data(), f0.width, f0.height, "put it", 1, 1, &msg));
  EXPECT_EQ(msg.num_tokens, static_cast<std::uint32_t>(n));
}

TEST(EpisodeSetup, PerturbationsLeaveTheTrainingDistribution) {
  for (std::uint64_t seed = 0; seed < 200; ++seed) {
    const EpisodeSetup in = sample_episode(Condition::kInDistribution, seed);
    const EpisodeSetup pos = sample_episode(Condition::kPositionPerturbation, seed);
    const EpisodeSetup task = sample_episode(Condition::kTaskPerturbation, seed);
    ASSERT_EQ(in.object_offsets_m.size(), 3u);
    for (std::size_t k = 0; k < 3; ++k) {
      EXPECT_LE(in.object_offsets_m[k].cwiseAbs().maxCoeff(), kTrainingRegionM + 1e-12);
      // Every object of a position perturbation lies outside the training region.
      EXPECT_GT(pos.object_offsets_m[k].cwiseAbs().maxCoeff(), kTrainingRegionM) << "seed " << seed;
    }
    const auto in_training = [](const Task& t) {
      for (const Task& u : training_tasks()) {
        if (u.object == t.object && u.placement == t.placement) return true;
      }
      return false;
    };
    EXPECT_TRUE(in_training(in.task));
    EXPECT_TRUE(in_training(pos.task));
    EXPECT_FALSE(in_training(task.task)) << task.task.instruction();
    EXPECT_EQ(sample_episode(Condition::kTaskPerturbation, seed).task.instruction(), task.task.instruction());
  }
}

TEST(Expert, MovesWithinItsLimitsAndEndsAtRest) {
  const ExpertConfig c;
  ScriptedExpert ex(c, {0.55, 0.12, 0.05}, {0.7, 0.25, 0.012}, {0.45, 0.0, 0.3}, {1.35, 0.12, 0.55});
  Eigen::Vector3d p = ex.p_cmd_m(), v = Eigen::Vector3d::Zero();
  const double dt = 0.01;
  double max_v = 0, t = 0, min_z = 1;
  int snaps = 0;
  bool closed = false;
  while (!ex.done() && t < 30) {
    ex.step(dt);
    t += dt;
    const Eigen::Vector3d v1 = (ex.p_cmd_m() - p) / dt;
    max_v = std::max(max_v, v1.norm());
    // Past the acceleration limit only on the last millimetre onto a waypoint (the arrival's snap).
    const double a = (v1 - v).norm() / dt;
    if (a > c.max_accel_mps2 * 1.01) {
      EXPECT_LE((ex.p_cmd_m() - p).norm(), 1e-3 + 1e-12) << "at t = " << t;
      ++snaps;
    }
    min_z = std::min(min_z, ex.p_cmd_m().z());
    closed = closed || ex.width_cmd_m() == 0;
    v = v1;
    p = ex.p_cmd_m();
  }
  EXPECT_TRUE(ex.done());
  EXPECT_TRUE(closed);
  EXPECT_LE(max_v, c.max_speed_mps + 1e-6);
  EXPECT_LE(snaps, 12) << "at most the last two steps of each of the six straight segments";
  EXPECT_NEAR(min_z, 0.05 - c.grasp_below_m, 1e-9);
  EXPECT_EQ(ex.width_cmd_m(), c.open_width_m);
  EXPECT_NEAR(p.z(), 0.012 + c.carry_above_m, 1e-9);
}

}  // namespace
}  // namespace pointact::rig
