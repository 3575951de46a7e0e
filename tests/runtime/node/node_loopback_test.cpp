// pointactd's node end to end over loopback DDS: what only real DDS can show. Chunks flow with
// increasing seq and the observation's stamps, the sub-goal switch and a new episode reach the wire,
// bad samples are refused after the DDS boundary's conversion, peers leave and return, shutdown under
// load leaves a hold. The tick's logic itself (every bad-input class, sub-goal latch, episode reset,
// depth frame by stamp) is tested without DDS on a fake clock in tests/runtime/pipeline.
#include "node_test_env.h"

namespace pointact::testing {
namespace {

struct Fixture {
  std::string dir;
  std::unique_ptr<Peer> peer;
  std::unique_ptr<RunningNode> running;
  int domain;

  Fixture(const std::string& name, int dom, const std::function<void(node::NodeConfig*)>& tweak = {}) : domain(dom) {
    dir = make_world(name);
    node::NodeConfig cfg = make_config(dir, domain);
    if (tweak) tweak(&cfg);
    std::unique_ptr<node::Node> n;
    const Status st = node::Node::create(cfg, &n);
    EXPECT_TRUE(st.is_ok()) << st.message();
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
    return eventually(
        [&] {
          msgs::Health h;
          while (peer->take_health(&h)) {
            if ((h.reasons & bits) == bits) {
              *out = h;
              return true;
            }
          }
          return false;
        },
        timeout_s);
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
  std::uint64_t ticks() const { return stats().ticks.load(); }
  /// Waits until the control loop has run `n` more ticks: a window that is not vacuous if the node stalls.
  void wait_ticks(std::uint64_t n) {
    const std::uint64_t t0 = ticks();
    ASSERT_TRUE(eventually([&] { return ticks() >= t0 + n; })) << "the control loop stalled";
  }
};

bool model_available() {
  if (model_path().empty()) {
    ADD_FAILURE() << "POINTACT_SMALL_MODEL is not set (ctest sets it to the generated device model)";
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

  // Chunks: increasing seq, observation stamp = a robot state stamp (not after publishing), the reference
  // pose = the state's TCP pose, target = the lifted target point, d = target − TCP.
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
  EXPECT_EQ(c.kind, static_cast<std::uint8_t>(msgs::ChunkKind::kMotion));
  EXPECT_EQ(c.episode_id, 1u);
  EXPECT_EQ(c.subgoal, static_cast<std::uint8_t>(msgs::Subgoal::kReachTarget));
  EXPECT_LE(c.observation_stamp_ns, c.publish_stamp_ns);
  EXPECT_GT(c.observation_stamp_ns, image_stamp - 1'000'000'000);
  EXPECT_DOUBLE_EQ(c.reference_position_m[0], 0.4);
  EXPECT_DOUBLE_EQ(c.reference_position_m[2], 0.3);
  EXPECT_EQ(c.horizon, 6);
  EXPECT_EQ(c.action_dim, 7);
  // Target at normalised (600, 500) of a table 0.8 m along base +x, camera at z = 0.5 m.
  EXPECT_NEAR(c.target_point_m[0], 0.8, 1e-3);
  EXPECT_NEAR(c.target_point_m[2], 0.5, 0.02);
  for (int i = 0; i < 3; ++i) EXPECT_NEAR(c.displacement_m[i], c.target_point_m[i] - c.reference_position_m[i], 1e-9);
  // Unnormalised into the statistics: ±0.02 m, ±0.1 rad, gripper [0, 0.08] m; valid for the horizon.
  const double lo[7] = {-0.02, -0.02, -0.02, -0.1, -0.1, -0.1, 0.0}, hi[7] = {0.02, 0.02, 0.02, 0.1, 0.1, 0.1, 0.08};
  for (int i = 0; i < c.horizon * c.action_dim; ++i) {
    ASSERT_TRUE(std::isfinite(c.actions[i]));
    EXPECT_GE(c.actions[i], lo[i % 7] - 1e-6);
    EXPECT_LE(c.actions[i], hi[i % 7] + 1e-6);
  }
  EXPECT_EQ(c.reference_valid, 1);
  EXPECT_NEAR(static_cast<double>(c.valid_until_ns - c.observation_stamp_ns), 6 * 0.1e9, 1e3);

  // Gripper closes on the object (not fully shut), then the TCP rises past 1 cm: transport to placement.
  // Fresh VL features first: the episode's one sample is valid for 2 s, and a machine stall longer than
  // that (seen once under ASan on a 2-core machine) left every later tick held for stale features.
  fx.peer->features(1);
  fx.peer->set_state([](msgs::RobotState* s) { s->finger_width_m[0] = s->finger_width_m[1] = 0.012; });
  fx.wait_ticks(3);
  fx.peer->set_state([](msgs::RobotState* s) { s->tcp_position_m[2] = 0.315; });
  ASSERT_TRUE(eventually([&] {
    while (fx.peer->take_chunk(&c)) {
      if (c.subgoal == static_cast<std::uint8_t>(msgs::Subgoal::kTransportToPlacement)) return true;
    }
    return false;
  })) << "no switch to placement";
  EXPECT_EQ(fx.stats().subgoal_switches.load(), 1u);
  // Placement (800, 700) lies right of and below the target: base −y and lower z.
  EXPECT_LT(c.target_point_m[1], -0.05);
  EXPECT_LT(c.target_point_m[2], 0.5);

  // New episode: no motion until its own grounding, then reach_target again.
  fx.peer->set_state(default_state);
  fx.start_episode(2);
  msgs::Health h;
  ASSERT_TRUE(fx.wait_health(msgs::bit(msgs::Reason::kGroundingMissing), &h));
  EXPECT_EQ(h.episode_id, 2u);
  EXPECT_EQ(h.subgoal, static_cast<std::uint8_t>(msgs::Subgoal::kReachTarget));
  EXPECT_EQ(h.state, static_cast<std::uint8_t>(msgs::HealthState::kHolding));
  fx.ground(2);
  ASSERT_TRUE(eventually([&] {
    while (fx.peer->take_chunk(&c)) {
      if (c.episode_id == 2 && c.kind == static_cast<std::uint8_t>(msgs::ChunkKind::kMotion)) return true;
    }
    return false;
  }));
  EXPECT_EQ(c.subgoal, static_cast<std::uint8_t>(msgs::Subgoal::kReachTarget));
}

// A bad sample over DDS: health carries its reason, a hold follows the last motion, and no motion chunk
// is published over the next ticks (counted, so a stalled node cannot pass).
void expect_no_motion_with(Fixture& fx, msgs::Reason reason, const char* name) {
  msgs::Health h;
  ASSERT_TRUE(fx.wait_health(msgs::bit(reason), &h)) << name << ": health never reported the reason";
  EXPECT_EQ(h.state, static_cast<std::uint8_t>(msgs::HealthState::kHolding)) << name;
  EXPECT_NE(h.detail[0], 0) << name;
  msgs::ActionChunk c;
  EXPECT_TRUE(eventually(
      [&] {
        while (fx.peer->take_chunk(&c)) {
          if (c.kind == static_cast<std::uint8_t>(msgs::ChunkKind::kHold)) return true;
        }
        return false;
      },
      2))
      << name << ": no hold chunk after motion stopped";
  EXPECT_EQ(c.horizon, 0) << name;
  while (fx.peer->take_chunk(&c)) {
  }
  const std::uint64_t before = fx.motion_chunks();
  fx.wait_ticks(10);
  EXPECT_EQ(fx.motion_chunks(), before) << name << ": motion while the input is bad";
  EXPECT_FALSE(fx.peer->take_chunk(&c) && c.kind == static_cast<std::uint8_t>(msgs::ChunkKind::kMotion)) << name;
}

TEST(NodeLoopback, BadSamplesOverDdsYieldNoMotionAndTheirReason) {
  if (!model_available()) return;
  Fixture fx("bad", 72);
  ASSERT_TRUE(fx.running);
  fx.start_episode(1);
  auto good = [&] {
    fx.peer->set_state(default_state);
    fx.peer->features(1);
    fx.ground(1);
    ASSERT_TRUE(eventually([&] {
      return (fx.stats().last_reasons.load() & ~msgs::bit(msgs::Reason::kDepthStale)) == 0 && fx.motion_chunks() > 0;
    })) << "did not recover: reasons "
        << fx.stats().last_reasons.load();
    const std::uint64_t n = fx.motion_chunks();
    ASSERT_TRUE(eventually([&] { return fx.motion_chunks() > n; }));
  };
  good();
  // The fields the node's DDS boundary converts: robot flags, non-finite floats, the raw VLM reply.
  const struct {
    const char* name;
    msgs::Reason reason;
    std::function<void(Fixture&)> make_bad;
  } cases[] = {
      {"emergency stop flag", msgs::Reason::kRobotFault,
       [](Fixture& f) { f.peer->set_state([](msgs::RobotState* s) { s->flags = msgs::kRobotFlagEstop; }); }},
      {"fault flag", msgs::Reason::kRobotFault,
       [](Fixture& f) { f.peer->set_state([](msgs::RobotState* s) { s->flags = msgs::kRobotFlagFault; }); }},
      {"emergency stop flag among unknown flags", msgs::Reason::kRobotFault,
       [](Fixture& f) {
         f.peer->set_state([](msgs::RobotState* s) { s->flags = 0xFFFF0000u | msgs::kRobotFlagEstop; });
       }},
      {"NaN in state", msgs::Reason::kStateInvalid,
       [](Fixture& f) { f.peer->set_state([](msgs::RobotState* s) { s->tcp_position_m[1] = std::nan(""); }); }},
      {"features that are not finite", msgs::Reason::kFeaturesInvalid,
       [](Fixture& f) { f.peer->features(1, 0, std::nanf("")); }},
      {"malformed VLM reply", msgs::Reason::kGroundingMalformed,
       [](Fixture& f) {
         f.peer->grounding_reply(1, f.peer->wait_image(), "[{\"point_2d\": [600, 500], \"role\": \"target\"},");
       }},
  };
  for (const auto& bc : cases) {
    SCOPED_TRACE(bc.name);
    bc.make_bad(fx);
    expect_no_motion_with(fx, bc.reason, bc.name);
    good();
  }
  // A well-formed VLM reply (fenced, as VLMs write it) crosses the boundary intact and is accepted.
  const std::uint64_t accepted = fx.stats().groundings_accepted.load();
  fx.peer->grounding_reply(1, fx.peer->wait_image(),
                           "```json\n[{\"point_2d\": [600, 500], \"label\": \"red cube\", \"role\": \"target\"},\n"
                           " {\"point_2d\": [800, 700], \"label\": \"plate\", \"role\": \"placement\"}]\n```");
  ASSERT_TRUE(eventually([&] { return fx.stats().groundings_accepted.load() > accepted; }));
}

TEST(NodeLoopback, HoldModePublishesExplicitHoldChunks) {
  if (!model_available()) return;
  Fixture fx("hold", 73, [](node::NodeConfig* c) { c->pipeline.hold_on_blocked = true; });
  ASSERT_TRUE(fx.running);
  msgs::ActionChunk c{};
  ASSERT_TRUE(eventually([&] { return fx.peer->take_chunk(&c); }));
  EXPECT_EQ(c.kind, static_cast<std::uint8_t>(msgs::ChunkKind::kHold));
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
  ASSERT_TRUE(eventually([&] { return (fx.stats().last_reasons.load() & msgs::bit(msgs::Reason::kStateStale)) != 0; }));
  const std::uint64_t stopped_at = fx.motion_chunks();
  fx.wait_ticks(10);
  EXPECT_EQ(fx.motion_chunks(), stopped_at);
  // It comes back: fresh state again, motion resumes with the held grounding (same episode).
  fx.peer = std::make_unique<Peer>(fx.domain);
  fx.peer->set_state(default_state);
  fx.peer->features(1);
  ASSERT_TRUE(eventually([&] { return fx.motion_chunks() > stopped_at + 3; })) << "no motion after the peer returned";
}

TEST(NodeLoopback, ShutdownWhilePeersPublishLeavesAHold) {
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
  fx.running->shutdown();  // a hang is caught by the ctest timeout
  flood = false;
  t.join();
  EXPECT_EQ(fx.running->rc, 0);
  // Commands stop, the arm stops: the newest chunk on the wire is a hold, after every motion chunk.
  msgs::ActionChunk c{}, last{};
  ASSERT_TRUE(eventually(
      [&] {
        while (fx.peer->take_chunk(&c)) last = c;
        return last.seq != 0 && last.kind == static_cast<std::uint8_t>(msgs::ChunkKind::kHold);
      },
      5))
      << "the last chunk after shutdown is not a hold";
  EXPECT_EQ(last.horizon, 0);
  EXPECT_EQ(last.episode_id, 1u);
}

}  // namespace
}  // namespace pointact::testing
