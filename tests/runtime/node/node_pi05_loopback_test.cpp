// pointactd's node with a π0.5 device model over loopback DDS: the architecture in the model picks the
// expert and its backbone input (the per-layer prefix K/V topic instead of VL features); chunks flow
// from an assembled observation, and a hostile or broken prefix sample (wrong width, layer count, dtype,
// a NaN, layers that disagree) yields no motion and names its reason, then a good one restores motion.
#include "node_test_env.h"

namespace pointact::testing {
namespace {

struct Pi05Fixture {
  std::string dir;
  std::unique_ptr<Peer> peer;
  std::unique_ptr<RunningNode> running;
  std::string summary;

  // features_max_age_ns > 0 replaces the loopback tests' 2 s.
  Pi05Fixture(const std::string& name, int domain, std::int64_t features_max_age_ns = 0) {
    dir = make_world(name);
    node::NodeConfig cfg = make_config(dir, domain);
    cfg.model_path = pi05_model_path();
    cfg.max_prefix_tokens = 64;
    if (features_max_age_ns > 0) cfg.pipeline.features_max_age_ns = features_max_age_ns;
    std::unique_ptr<node::Node> n;
    const Status st = node::Node::create(cfg, &n, &summary);
    EXPECT_TRUE(st.is_ok()) << st.message();
    if (!n) return;
    peer = std::make_unique<Peer>(domain, true);
    peer->set_state(default_state);
    running = std::make_unique<RunningNode>(std::move(n));
  }
  ~Pi05Fixture() {
    running.reset();
    peer.reset();
  }
  std::uint64_t motion_chunks() const { return running->node->stats().motion_chunks.load(); }
  std::uint64_t ticks() const { return running->node->stats().ticks.load(); }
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
  void ground(std::uint64_t episode) {
    const std::int64_t stamp = peer->wait_image();
    ASSERT_NE(stamp, 0) << "no VLM image from the node";
    peer->grounding(episode, stamp, 600, 500, 800, 700);
  }
};

bool pi05_model_available() {
  if (pi05_model_path().empty()) {
    ADD_FAILURE() << "POINTACT_SMALL_MODEL is not set (ctest sets it; the π0.5 model is made beside it)";
    return false;
  }
  return true;
}

std::string detail_of(const msgs::Health& h) {
  return std::string(reinterpret_cast<const char*>(h.detail),
                     strnlen(reinterpret_cast<const char*>(h.detail), sizeof h.detail));
}

TEST(NodePi05Loopback, TheModelPicksTheExpertAndChunksFlowFromPrefixKv) {
  if (!pi05_model_available()) return;
  // It sends each observation's prefix once and then waits for several chunks from it: under the
  // sanitizers with other tests beside it, a fresh-clone CI run took longer than the loopback tests' 2 s
  // (the prefix was 2.5 s old), and the chunks after that were holds. This test is not about the age.
  Pi05Fixture fx("pi05_flow", 86, std::int64_t{30'000'000'000});
  ASSERT_TRUE(fx.running);
  EXPECT_NE(fx.summary.find("pi0.5 expert, 3 layers x 64 wide"), std::string::npos) << fx.summary;
  fx.peer->instruction(1, "put the red cube on the plate");
  fx.ground(1);
  msgs::Health h;
  ASSERT_TRUE(fx.wait_health(msgs::bit(msgs::Reason::kFeaturesMissing), &h));
  EXPECT_NE(detail_of(h).find("no prefix K/V received yet"), std::string::npos) << detail_of(h);
  EXPECT_EQ(fx.motion_chunks(), 0u);
  fx.peer->prefix(1, 1);
  // The chunk reader keeps only the latest sample: take the chunks as they arrive and keep a motion one.
  msgs::ActionChunk c{};
  bool motion_received = false;
  ASSERT_TRUE(eventually([&] {
    msgs::ActionChunk x{};
    while (fx.peer->take_chunk(&x)) {
      if (x.kind == static_cast<std::uint8_t>(msgs::ChunkKind::kMotion)) {
        c = x;
        motion_received = true;
      }
    }
    return motion_received && fx.motion_chunks() >= 3;
  })) << "no motion chunks from a whole prefix (published: "
      << fx.motion_chunks() << ")";
  EXPECT_EQ(c.horizon, 5);  // the fixture expert's horizon
  EXPECT_EQ(c.action_dim, 7);
  for (int i = 0; i < 3; ++i) EXPECT_NEAR(c.displacement_m[i], c.target_point_m[i] - c.reference_position_m[i], 1e-9);
  // Unnormalised with the q01 / q99 statistics: ±0.02 m, ±0.1 rad, gripper [0, 0.08] m.
  const double lo[7] = {-0.02, -0.02, -0.02, -0.1, -0.1, -0.1, 0.0}, hi[7] = {0.02, 0.02, 0.02, 0.1, 0.1, 0.1, 0.08};
  for (int i = 0; i < c.horizon * c.action_dim; ++i) {
    ASSERT_TRUE(std::isfinite(c.actions[i]));
    EXPECT_GE(c.actions[i], lo[i % 7] - 1e-6);
    EXPECT_LE(c.actions[i], hi[i % 7] + 1e-6);
  }
  // An observation whose layers are only partly sent is never used: motion continues on the last whole one.
  fx.peer->prefix(1, 2, 20, [](msgs::PrefixKv* p) {
    if (p->layer == 1) p->observation_id = 3;  // layer 1 belongs to another (newer) observation
  });
  const std::uint64_t n = fx.motion_chunks();
  ASSERT_TRUE(eventually([&] { return fx.motion_chunks() > n + 3; }));
}

TEST(NodePi05Loopback, BadPrefixSamplesYieldNoMotionAndTheirReason) {
  if (!pi05_model_available()) return;
  Pi05Fixture fx("pi05_bad", 87);
  ASSERT_TRUE(fx.running);
  fx.peer->instruction(1, "put the red cube on the plate");
  fx.ground(1);
  std::uint64_t obs = 0;
  auto good = [&] {
    fx.peer->prefix(1, ++obs);
    ASSERT_TRUE(eventually([&] {
      return (fx.running->node->stats().last_reasons.load() & ~msgs::bit(msgs::Reason::kDepthStale)) == 0;
    })) << "did not recover: reasons "
        << fx.running->node->stats().last_reasons.load();
    const std::uint64_t n = fx.motion_chunks();
    ASSERT_TRUE(eventually([&] { return fx.motion_chunks() > n; }));
  };
  good();
  const struct {
    const char* name;
    const char* expect;
    std::function<void(msgs::PrefixKv*)> edit;
  } cases[] = {
      {"wrong KV width", "kv_width 8, the model's expert attends with 16", [](msgs::PrefixKv* p) { p->kv_width = 8; }},
      {"wrong layer count", "the model's expert has 3 layers", [](msgs::PrefixKv* p) { p->num_layers = 4; }},
      {"f32 dtype", "dtype 0 is not bf16", [](msgs::PrefixKv* p) { p->dtype = 0; }},
      {"NaN in layer 2", "layer 2: token 3 element 5 is not finite",
       [](msgs::PrefixKv* p) {
         if (p->layer != 2) return;
         const std::uint16_t nan = 0x7FC0;
         std::memcpy(p->data + 2 * (3 * kPi05KvWidth + 5), &nan, 2);
       }},
      {"layers that disagree", "disagrees with its first layer",
       [](msgs::PrefixKv* p) {
         if (p->layer == 1) p->num_tokens = 19, p->data_length = 2 * 2 * 19 * kPi05KvWidth;
       }},
      {"short data", "data_length", [](msgs::PrefixKv* p) { p->data_length -= 2; }},
      {"no valid token", "valid is all zero", [](msgs::PrefixKv* p) { std::memset(p->valid, 0, sizeof p->valid); }},
      {"more tokens than the capacity", "expected 1..64", [](msgs::PrefixKv* p) { p->num_tokens = 65; }},
  };
  for (const auto& bc : cases) {
    SCOPED_TRACE(bc.name);
    fx.peer->prefix(1, ++obs, 20, bc.edit);
    msgs::Health h;
    ASSERT_TRUE(fx.wait_health(msgs::bit(msgs::Reason::kFeaturesInvalid), &h)) << bc.name;
    EXPECT_EQ(h.state, static_cast<std::uint8_t>(msgs::HealthState::kHolding)) << bc.name;
    EXPECT_NE(detail_of(h).find(bc.expect), std::string::npos) << bc.name << ": " << detail_of(h);
    const std::uint64_t before = fx.motion_chunks();
    const std::uint64_t t0 = fx.ticks();
    ASSERT_TRUE(eventually([&] { return fx.ticks() >= t0 + 10; }));
    EXPECT_EQ(fx.motion_chunks(), before) << bc.name << ": motion while the prefix is bad";
    good();
  }
}

}  // namespace
}  // namespace pointact::testing
