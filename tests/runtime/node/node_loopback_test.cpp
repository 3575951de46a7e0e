// pointactd's node end to end over loopback DDS (issue 5): chunks flow with increasing seq and the
// observation's stamps, the sub-goal switches when the gripper closes and rises and resets with a new
// episode, and every bad input gives no motion and its own health reason.
#include "node_test_env.h"

namespace pointact::testing {
namespace {

constexpr std::uint32_t kReason(std::uint32_t bit) { return bit; }

struct Fixture {
  std::string dir;
  std::unique_ptr<Peer> peer;
  std::unique_ptr<RunningNode> running;
  int domain;

  Fixture(const std::string& name, int dom, const std::function<void(node::NodeConfig*)>& tweak = {}) : domain(dom) {
    dir = make_world(name);
    node::NodeConfig cfg = make_config(dir, domain);
    if (tweak) tweak(&cfg);
    std::string err;
    auto n = node::Node::create(cfg, &err);
    EXPECT_TRUE(n) << err;
    if (!n) return;
    peer = std::make_unique<Peer>(domain);  // the node created the domain with the loopback profile
    peer->set_state(default_state);
    running = std::make_unique<RunningNode>(std::move(n));
  }
  ~Fixture() {
    running.reset();
    peer.reset();
  }
  const node::NodeStats& stats() const { return running->node->stats(); }

  /// Waits for a health sample whose reasons include all of `bits` and returns it.
  bool wait_health(std::uint32_t bits, msgs::Health* out, double timeout_s = 10) {
    return eventually([&] {
      msgs::Health h;
      while (peer->take_health(&h)) {
        if ((h.reasons & bits) == bits) {
          *out = h;
          return true;
        }
      }
      return false;
    }, timeout_s);
  }
  /// Episode set-up: instruction, features, and a good grounding in the middle of the table.
  std::int64_t ground(std::uint64_t episode, double tx = 600, double ty = 500, double px = 800, double py = 700) {
    const std::int64_t stamp = peer->wait_image();
    EXPECT_NE(stamp, 0) << "no VLM image from the node";
    peer->grounding(episode, stamp, tx, ty, px, py);
    return stamp;
  }
  void start_episode(std::uint64_t episode) {
    peer->instruction(episode, "put the red cube on the plate");
    peer->features(episode);
  }
  std::uint64_t motion_chunks() const { return stats().motion_chunks.load(); }
};

bool model_available() {
  if (model_path().empty()) {
    ADD_FAILURE() << "POINTACT_NODE_MODEL is not set (ctest sets it to the generated device model)";
    return false;
  }
  return true;
}

TEST(NodeLoopback, ChunksFlowSubgoalSwitchesAndResetsOnNewEpisode) {
  if (!model_available()) return;
  Fixture fx("flow", 71);
  ASSERT_TRUE(fx.running);
  fx.start_episode(1);
  const std::int64_t image_stamp = fx.ground(1);
  ASSERT_TRUE(eventually([&] { return fx.motion_chunks() >= 5; })) << "no chunks after a good grounding";

  // Chunks: increasing seq, observation stamp = a robot state stamp (not in the future, recent), the
  // reference pose = the state's TCP pose, target = the lifted target point, d = target − TCP.
  msgs::ActionChunk c{};
  std::uint64_t last_seq = 0;
  int seen = 0;
  ASSERT_TRUE(eventually([&] {
    while (fx.peer->take_chunk(&c)) {
      EXPECT_GT(c.seq, last_seq);
      last_seq = c.seq;
      ++seen;
    }
    return seen >= 3;
  }));
  EXPECT_EQ(c.kind, pointact_msgs_msg_ActionChunk_Constants_KIND_MOTION);
  EXPECT_EQ(c.episode_id, 1u);
  EXPECT_EQ(c.subgoal, pointact_msgs_msg_ActionChunk_Constants_SUBGOAL_REACH_TARGET);
  EXPECT_LE(c.observation_stamp_ns, c.publish_stamp_ns);
  EXPECT_LT(c.publish_stamp_ns - c.observation_stamp_ns, 200'000'000);
  EXPECT_GT(c.observation_stamp_ns, image_stamp - 1'000'000'000);
  EXPECT_DOUBLE_EQ(c.reference_position_m[0], 0.4);
  EXPECT_DOUBLE_EQ(c.reference_position_m[2], 0.3);
  EXPECT_EQ(c.horizon, 6);
  EXPECT_EQ(c.action_dim, 7);
  // Target at normalised (600, 500) of a table 0.8 m along base +x, camera at z = 0.5 m.
  EXPECT_NEAR(c.target_point_m[0], 0.8, 1e-3);
  EXPECT_NEAR(c.target_point_m[2], 0.5, 0.02);
  for (int i = 0; i < 3; ++i) EXPECT_NEAR(c.displacement_m[i], c.target_point_m[i] - c.reference_position_m[i], 1e-9);
  for (int i = 0; i < c.horizon * c.action_dim; ++i) {
    ASSERT_TRUE(std::isfinite(c.actions[i]));
    EXPECT_LE(std::fabs(c.actions[i]), 0.05f + 1e-6f);  // unnormalised into the statistics' [-0.05, 0.05]
  }

  // Gripper closes on the object (not fully shut), then the TCP rises 0.5 cm: still reaching.
  fx.peer->set_state([](msgs::RobotState* s) { s->finger_width_m[0] = s->finger_width_m[1] = 0.012; });
  std::this_thread::sleep_for(std::chrono::milliseconds(150));
  fx.peer->set_state([](msgs::RobotState* s) { s->tcp_position_m[2] = 0.305; });
  std::this_thread::sleep_for(std::chrono::milliseconds(150));
  EXPECT_EQ(fx.stats().subgoal_switches.load(), 0u);
  // Rises past 1 cm: transport to the placement point.
  fx.peer->set_state([](msgs::RobotState* s) { s->tcp_position_m[2] = 0.315; });
  ASSERT_TRUE(eventually([&] {
    while (fx.peer->take_chunk(&c)) {
      if (c.subgoal == pointact_msgs_msg_ActionChunk_Constants_SUBGOAL_TRANSPORT_TO_PLACEMENT) return true;
    }
    return false;
  })) << "no switch to placement";
  EXPECT_EQ(fx.stats().subgoal_switches.load(), 1u);
  EXPECT_NEAR(c.target_point_m[0], 0.8, 1e-3);
  // Placement (800, 700) lies right of and below the target: base −y and lower z.
  EXPECT_LT(c.target_point_m[1], -0.05);
  EXPECT_LT(c.target_point_m[2], 0.5);
  // Latched: lowering the gripper again does not switch back.
  fx.peer->set_state([](msgs::RobotState* s) { s->tcp_position_m[2] = 0.30; });
  std::this_thread::sleep_for(std::chrono::milliseconds(150));
  while (fx.peer->take_chunk(&c)) EXPECT_EQ(c.subgoal, 1);

  // New episode: no motion until its own grounding, then reach_target again.
  fx.peer->set_state(default_state);
  fx.start_episode(2);
  msgs::Health h;
  ASSERT_TRUE(fx.wait_health(pointact_msgs_msg_Health_Constants_REASON_GROUNDING_MISSING, &h));
  EXPECT_EQ(h.episode_id, 2u);
  EXPECT_EQ(h.subgoal, 0);
  fx.ground(2);
  ASSERT_TRUE(eventually([&] {
    while (fx.peer->take_chunk(&c)) {
      if (c.episode_id == 2 && c.kind == pointact_msgs_msg_ActionChunk_Constants_KIND_MOTION) return true;
    }
    return false;
  }));
  EXPECT_EQ(c.subgoal, pointact_msgs_msg_ActionChunk_Constants_SUBGOAL_REACH_TARGET);
  fx.running->shutdown();
  EXPECT_EQ(fx.running->rc, 0);
}

// Each bad input: health carries its reason and no motion chunk is published while it lasts.
struct BadCase {
  const char* name;
  std::uint32_t reason;
  std::function<void(Fixture&)> make_bad;
};

void expect_no_motion_with(Fixture& fx, std::uint32_t reason, const char* name, bool was_moving = true) {
  msgs::Health h;
  ASSERT_TRUE(fx.wait_health(reason, &h)) << name << ": health never reported the reason";
  EXPECT_EQ(h.state, pointact_msgs_msg_Health_Constants_STATE_HOLDING) << name;
  EXPECT_NE(h.detail[0], 0) << name;
  msgs::ActionChunk c;
  if (was_moving) {
    // The arm's newest command must not stay a motion chunk: one hold goes out when motion stops.
    EXPECT_TRUE(eventually([&] {
      while (fx.peer->take_chunk(&c)) {
        if (c.kind == pointact_msgs_msg_ActionChunk_Constants_KIND_HOLD) return true;
      }
      return false;
    }, 2)) << name << ": no hold chunk after motion stopped";
    EXPECT_EQ(c.horizon, 0) << name;
  }
  // Drain, then check that no motion chunk arrives while the condition holds.
  while (fx.peer->take_chunk(&c)) {
  }
  const std::uint64_t before = fx.motion_chunks();
  std::this_thread::sleep_for(std::chrono::milliseconds(300));
  EXPECT_EQ(fx.motion_chunks(), before) << name << ": motion while the input is bad";
  EXPECT_FALSE(fx.peer->take_chunk(&c) && c.kind == pointact_msgs_msg_ActionChunk_Constants_KIND_MOTION) << name;
}

TEST(NodeLoopback, EveryBadInputYieldsNoMotionAndItsReason) {
  if (!model_available()) return;
  Fixture fx("bad", 72);
  ASSERT_TRUE(fx.running);
  fx.start_episode(1);
  // No grounding yet.
  expect_no_motion_with(fx, pointact_msgs_msg_Health_Constants_REASON_GROUNDING_MISSING, "no grounding yet", false);

  auto good = [&] {
    fx.peer->set_state(default_state);
    fx.peer->state_stamp_offset_ns = 0;
    fx.peer->features(1);
    fx.ground(1);
    ASSERT_TRUE(eventually([&] {
      return (fx.stats().last_reasons.load() & ~pointact_msgs_msg_Health_Constants_REASON_DEPTH_STALE) == 0 &&
             fx.motion_chunks() > 0;
    })) << "did not recover: reasons " << fx.stats().last_reasons.load();
    const std::uint64_t n = fx.motion_chunks();
    ASSERT_TRUE(eventually([&] { return fx.motion_chunks() > n; }));
  };
  good();

  const std::vector<BadCase> cases = {
      {"stale state", pointact_msgs_msg_Health_Constants_REASON_STATE_STALE,
       [](Fixture& f) { f.peer->state_stamp_offset_ns = -2'000'000'000; }},
      {"stale features", pointact_msgs_msg_Health_Constants_REASON_FEATURES_STALE,
       [](Fixture& f) { f.peer->features(1, -5'000'000'000LL); }},
      {"features stamped in the future (clock skew)", pointact_msgs_msg_Health_Constants_REASON_FEATURES_STALE,
       [](Fixture& f) { f.peer->features(1, 5'000'000'000LL); }},
      {"features that are not finite", pointact_msgs_msg_Health_Constants_REASON_FEATURES_INVALID,
       [](Fixture& f) { f.peer->features(1, 0, std::nanf("")); }},
      {"NaN in state", pointact_msgs_msg_Health_Constants_REASON_STATE_INVALID,
       [](Fixture& f) { f.peer->set_state([](msgs::RobotState* s) { s->tcp_position_m[1] = std::nan(""); }); }},
      {"grounding on zero depth", pointact_msgs_msg_Health_Constants_REASON_GROUNDING_NO_DEPTH,
       [](Fixture& f) { f.ground(1, 50, 500, 800, 700); }},  // u = 50/1000 * 64 = 3 px: inside the hole
      {"grounding outside the image", pointact_msgs_msg_Health_Constants_REASON_GROUNDING_OUTSIDE_IMAGE,
       [](Fixture& f) { f.ground(1, 1200, 500, 800, 700); }},
      {"grounding for another episode", pointact_msgs_msg_Health_Constants_REASON_GROUNDING_OTHER_EPISODE,
       [](Fixture& f) { f.peer->grounding(7, f.peer->wait_image(), 600, 500, 800, 700); }},
      {"malformed VLM reply", pointact_msgs_msg_Health_Constants_REASON_GROUNDING_MALFORMED,
       [](Fixture& f) { f.peer->grounding_reply(1, f.peer->wait_image(), "[{\"point_2d\": [600, 500], \"role\": \"target\"},"); }},
      {"grounding for an image not in the depth history", pointact_msgs_msg_Health_Constants_REASON_GROUNDING_NO_FRAME,
       [](Fixture& f) { f.peer->grounding(1, f.peer->wait_image() - 10'000'000'000LL, 600, 500, 800, 700); }},
      {"features of another episode", pointact_msgs_msg_Health_Constants_REASON_FEATURES_OTHER_EPISODE,
       [](Fixture& f) { f.peer->features(9); }},
  };
  for (const BadCase& bc : cases) {
    SCOPED_TRACE(bc.name);
    bc.make_bad(fx);
    expect_no_motion_with(fx, kReason(bc.reason), bc.name);
    good();
  }
  // A well-formed VLM reply (fenced, as VLMs write it) is accepted.
  fx.peer->grounding_reply(1, fx.peer->wait_image(),
                           "```json\n[{\"point_2d\": [600, 500], \"label\": \"red cube\", \"role\": \"target\"},\n"
                           " {\"point_2d\": [800, 700], \"label\": \"plate\", \"role\": \"placement\"}]\n```");
  const std::uint64_t accepted = fx.stats().groundings_accepted.load();
  ASSERT_TRUE(eventually([&] { return fx.stats().groundings_accepted.load() > accepted; }));
}

TEST(NodeLoopback, HoldModePublishesExplicitHoldChunks) {
  if (!model_available()) return;
  Fixture fx("hold", 73, [](node::NodeConfig* c) { c->publish_hold = true; });
  ASSERT_TRUE(fx.running);
  msgs::ActionChunk c{};
  ASSERT_TRUE(eventually([&] { return fx.peer->take_chunk(&c); }));
  EXPECT_EQ(c.kind, pointact_msgs_msg_ActionChunk_Constants_KIND_HOLD);
  EXPECT_EQ(c.horizon, 0);
  EXPECT_EQ(fx.motion_chunks(), 0u);
}

TEST(NodeLoopback, PeerThatDisappearsAndReturnsIsHandled) {
  if (!model_available()) return;
  Fixture fx("peer_gone", 74);
  ASSERT_TRUE(fx.running);
  fx.start_episode(1);
  fx.ground(1);
  ASSERT_TRUE(eventually([&] { return fx.motion_chunks() > 3; }));
  fx.peer.reset();  // every peer entity gone: state goes stale, motion stops
  ASSERT_TRUE(eventually([&] {
    return (fx.stats().last_reasons.load() & pointact_msgs_msg_Health_Constants_REASON_STATE_STALE) != 0;
  }));
  const std::uint64_t stopped_at = fx.motion_chunks();
  std::this_thread::sleep_for(std::chrono::milliseconds(200));
  EXPECT_EQ(fx.motion_chunks(), stopped_at);
  // It comes back: fresh state again, motion resumes with the held grounding (same episode).
  fx.peer = std::make_unique<Peer>(fx.domain);
  fx.peer->set_state(default_state);
  fx.peer->features(1);
  ASSERT_TRUE(eventually([&] { return fx.motion_chunks() > stopped_at + 3; })) << "no motion after the peer returned";
}

TEST(NodeLoopback, ShutdownWhilePeersPublishIsClean) {
  if (!model_available()) return;
  Fixture fx("shutdown", 75);
  ASSERT_TRUE(fx.running);
  fx.start_episode(1);
  fx.ground(1);
  ASSERT_TRUE(eventually([&] { return fx.motion_chunks() > 2; }));
  std::atomic<bool> flood{true};
  std::thread t([&] {
    while (flood) fx.peer->features(1);
  });
  const auto t0 = std::chrono::steady_clock::now();
  fx.running->shutdown();
  const double s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  flood = false;
  t.join();
  EXPECT_EQ(fx.running->rc, 0);  // a hang would be caught by the ctest timeout
  std::printf("shutdown while a peer floods VL features: %.0f ms\n", s * 1e3);
}

}  // namespace
}  // namespace pointact::testing
