// pointact-vlm's bridge against the rig's stand-in VLM server, over loopback DDS and HTTP: each point
// format end to end; each server fault (the bridge retries or gives up as configured, says so on
// vlm_health, never publishes a wrong grounding); a newer episode abandoning the request in flight; the
// grounding naming exactly the image that was sent; pointactd asking again.
#include "pointact/vlm/bridge.h"

#include <gtest/gtest.h>

#include <chrono>
#include <cmath>
#include <csignal>
#include <cstring>
#include <functional>
#include <memory>
#include <string>
#include <thread>
#include <vector>

#include "pointact/core/clock.h"
#include "pointact/dds/participant.h"
#include "pointact/rig/vlm_server.h"
#include "pointact/sensors/jpeg_encoder.h"

namespace pointact::vlm {
namespace {

// As pointact-vlm's main does: a socket the server closed must not kill the process.
const bool kSigpipeIgnored = [] {
  std::signal(SIGPIPE, SIG_IGN);
  return true;
}();

constexpr int kW = 64, kH = 48;
constexpr int kDomain = 86;  // 86: private to this test binary (one test per process under ctest)

// The stand-in VLM's answer: fixed points (target (600, 400), placement (200, 800) in [0, 1000]).
std::string reply_in(ReplyFormat f, double scale = 1.0) {
  const double tx = 600 * scale, ty = 400 * scale, px = 200 * scale, py = 800 * scale;
  char buf[512];
  switch (f) {
    case ReplyFormat::kQwen3Vl:
      std::snprintf(buf, sizeof buf,
                    "[{\"point_2d\": [%g, %g], \"label\": \"cube\", \"role\": \"target\"}, {\"point_2d\": [%g, %g], "
                    "\"label\": \"plate\", \"role\": \"placement\"}]",
                    tx, ty, px, py);
      break;
    case ReplyFormat::kMolmo:
      std::snprintf(
          buf, sizeof buf,
          "<point x=\"%g\" y=\"%g\" alt=\"cube\">cube</point><point x=\"%g\" y=\"%g\" alt=\"plate\">plate</point>",
          tx / 10, ty / 10, px / 10, py / 10);
      break;
    case ReplyFormat::kGeminiEr:
      std::snprintf(buf, sizeof buf,
                    "[{\"point\": [%g, %g], \"label\": \"cube\"}, {\"point\": [%g, %g], \"label\": \"plate\"}]", ty, tx,
                    py, px);
      break;
  }
  return buf;
}

std::vector<std::uint8_t> jpeg_of(std::uint8_t shade) {
  std::vector<std::uint8_t> rgb(static_cast<std::size_t>(kW) * kH * 3);
  for (std::size_t i = 0; i < rgb.size(); ++i) rgb[i] = static_cast<std::uint8_t>(shade + (i % 3) * 40);
  std::vector<std::uint8_t> out(65536);
  std::size_t n = 0;
  EXPECT_TRUE(sensors::encode_jpeg(rgb.data(), kW, kH, 90, out.data(), out.size(), &n).is_ok());
  out.resize(n);
  return out;
}

// The bridge, the stand-in server and pointactd's side of DDS, in one process (one participant).
struct World {
  std::unique_ptr<rig::VlmServer> server;
  dds::Participant pp;
  std::unique_ptr<Bridge> bridge;
  std::atomic<bool> stop{false};
  std::thread thread;
  dds::Writer<msgs::Instruction> instruction_wr;
  dds::Writer<msgs::CompressedImage> image_wr;
  dds::Writer<msgs::Health> health_wr;
  dds::Reader<msgs::Grounding> grounding_rd;
  dds::Reader<msgs::VlmHealth> vlm_health_rd;
  std::unique_ptr<msgs::CompressedImage> image = std::make_unique<msgs::CompressedImage>();
  std::unique_ptr<msgs::Grounding> grounding = std::make_unique<msgs::Grounding>();
  BridgeConfig cfg;

  explicit World(ReplyFormat format = ReplyFormat::kQwen3Vl, const std::function<void(BridgeConfig*)>& tweak = {},
                 double fault_latency_s = 1.5) {
    rig::VlmServerConfig sc;
    sc.expect_width = kW;
    sc.expect_height = kH;
    sc.fault_latency_s = fault_latency_s;
    Status st = rig::VlmServer::start(
        sc,
        [format](const rig::VlmRequestSeen&, double scale, std::string* content, std::string*) {
          *content = reply_in(format, scale);
          return true;
        },
        &server);
    EXPECT_TRUE(st.is_ok()) << st.message();
    if (!st.is_ok()) return;
    cfg.url = server->url();
    cfg.model = sc.model;
    cfg.format = format;
    cfg.connect_timeout_ms = 500;
    cfg.timeout_ms = 3000;
    cfg.retry.max_attempts = 3;
    cfg.retry.initial_backoff_ns = 20'000'000;
    cfg.retry.max_backoff_ns = 50'000'000;
    cfg.reground_interval_ns = 200'000'000;
    cfg.health_rate_hz = 20;
    cfg.dds.domain_id = kDomain;
    cfg.dds.profile = "loopback";
    if (tweak) tweak(&cfg);
    st = pp.create(cfg.dds);
    if (st.is_ok()) st = Bridge::create(cfg, "", pp.handle(), &bridge, [](const char*) {});
    if (st.is_ok()) st = instruction_wr.create(pp.handle());
    if (st.is_ok()) st = image_wr.create(pp.handle());
    if (st.is_ok()) st = health_wr.create(pp.handle());
    if (st.is_ok()) st = grounding_rd.create(pp.handle());
    if (st.is_ok()) st = vlm_health_rd.create(pp.handle());
    EXPECT_TRUE(st.is_ok()) << st.message();
    if (!st.is_ok()) return;
    thread = std::thread([this] { bridge->run(&stop); });
    // The bridge's readers and writers are matched before a test publishes.
    for (int i = 0; i < 400 && (grounding_rd.matched_writers() == 0 || instruction_wr.matched_readers() == 0 ||
                                image_wr.matched_readers() == 0);
         ++i) {
      std::this_thread::sleep_for(std::chrono::milliseconds(5));
    }
  }
  ~World() {
    stop = true;
    if (thread.joinable()) thread.join();
  }
  bool ok() const { return bridge != nullptr; }
  void instruct(std::uint64_t episode, const char* text = "put the cube on the plate") {
    msgs::Instruction ins{};
    ins.stamp_ns = core::now_ns();
    ins.episode_id = episode;
    ins.text_length = msgs::set_text(ins.text, sizeof ins.text, text);
    ASSERT_TRUE(instruction_wr.write(ins).is_ok());
    std::this_thread::sleep_for(std::chrono::milliseconds(20));  // the instruction first, then the image
  }
  std::int64_t send_image(std::uint8_t shade = 80) {
    const std::vector<std::uint8_t> jpeg = jpeg_of(shade);
    std::memset(image.get(), 0, sizeof(msgs::CompressedImage));
    image->stamp_ns = core::now_ns();
    image->width = kW;
    image->height = kH;
    image->format = static_cast<std::uint8_t>(msgs::ImageFormat::kJpeg);
    image->data_length = static_cast<std::uint32_t>(jpeg.size());
    std::memcpy(image->data, jpeg.data(), jpeg.size());
    EXPECT_TRUE(image_wr.write(*image).is_ok());
    return image->stamp_ns;
  }
  /// The next grounding within `timeout_s`, or false.
  bool wait_grounding(double timeout_s) {
    const std::int64_t end = core::monotonic_ns() + static_cast<std::int64_t>(timeout_s * 1e9);
    while (core::monotonic_ns() < end) {
      if (grounding_rd.take(grounding.get())) return true;
      std::this_thread::sleep_for(std::chrono::milliseconds(5));
    }
    return false;
  }
  /// The newest vlm_health after `settle_s`.
  msgs::VlmHealth health_after(double settle_s) {
    std::this_thread::sleep_for(std::chrono::duration<double>(settle_s));
    msgs::VlmHealth h{};
    msgs::VlmHealth tmp{};
    for (int i = 0; i < 100; ++i) {
      if (vlm_health_rd.take(&tmp)) h = tmp;
      std::this_thread::sleep_for(std::chrono::milliseconds(5));
    }
    return h;
  }
};

TEST(Bridge, EachPointFormatGroundsTheImageItSent) {
  for (ReplyFormat f : {ReplyFormat::kQwen3Vl, ReplyFormat::kMolmo, ReplyFormat::kGeminiEr}) {
    SCOPED_TRACE(reply_format_name(f));
    World w(f);
    ASSERT_TRUE(w.ok());
    w.instruct(1);
    const std::int64_t stamp = w.send_image();
    ASSERT_TRUE(w.wait_grounding(5)) << "no grounding";
    const msgs::Grounding& g = *w.grounding;
    EXPECT_EQ(g.episode_id, 1u);
    EXPECT_EQ(g.source_stamp_ns, stamp);
    EXPECT_EQ(g.image_width, static_cast<std::uint32_t>(kW));
    EXPECT_EQ(g.reply_format, static_cast<std::uint8_t>(f));
    ASSERT_EQ(g.num_points, 2);
    EXPECT_EQ(g.coord_mode, static_cast<std::uint8_t>(msgs::CoordMode::kNormalized1000));
    EXPECT_DOUBLE_EQ(g.points[0].u, 600);  // target
    EXPECT_DOUBLE_EQ(g.points[0].v, 400);
    EXPECT_DOUBLE_EQ(g.points[1].u, 200);  // placement
    EXPECT_DOUBLE_EQ(g.points[1].v, 800);
    EXPECT_EQ(std::string(reinterpret_cast<const char*>(g.reply), g.reply_length), reply_in(f));
    EXPECT_EQ(std::string(reinterpret_cast<const char*>(g.model), g.model_length), "pointact-rig-oracle");
    EXPECT_GT(g.request_latency_us, 0u);
    EXPECT_EQ(w.server->chat_requests(), 1);
  }
}

TEST(Bridge, EveryServerFaultIsRetriedOrReportedAndNeverAWrongGrounding) {
  struct Case {
    const char* name;
    std::vector<rig::VlmFault> faults;
    bool grounding;         ///< a grounding arrives
    bool points;            ///< …with parsed points
    int attempts;           ///< HTTP attempts the server saw
    std::uint32_t reasons;  ///< vlm_health reasons that must be set
    std::function<void(BridgeConfig*)> tweak;
  };
  using F = rig::VlmFault;
  const auto R = [](msgs::VlmReason r) { return msgs::bit(r); };
  const std::vector<Case> cases = {
      {"500 once, then an answer", {F::kHttp500}, true, true, 2, R(msgs::VlmReason::kHttpError), {}},
      {"429 once, then an answer", {F::kHttp429}, true, true, 2, R(msgs::VlmReason::kHttpError), {}},
      {"connection reset once", {F::kReset}, true, true, 2, R(msgs::VlmReason::kUnreachable), {}},
      {"truncated body once", {F::kTruncatedBody}, true, true, 2, R(msgs::VlmReason::kUnreachable), {}},
      {"slower than the timeout once",
       {F::kLatency},
       true,
       true,
       2,
       R(msgs::VlmReason::kUnreachable),
       [](BridgeConfig* c) { c->timeout_ms = 300; }},
      {"500 on every attempt",
       {F::kHttp500, F::kHttp500, F::kHttp500},
       false,
       false,
       3,
       R(msgs::VlmReason::kHttpError) | R(msgs::VlmReason::kGaveUp),
       {}},
      {"a body that is not a completion", {F::kMalformedBody}, false, false, 1, R(msgs::VlmReason::kMalformed), {}},
      {"a model the server does not serve (404, not retried)",
       {},
       false,
       false,
       1,
       R(msgs::VlmReason::kHttpError) | R(msgs::VlmReason::kGaveUp),
       [](BridgeConfig* c) { c->model = "other-model"; }},
      {"coordinates for another image size", {F::kWrongSize}, true, false, 1, R(msgs::VlmReason::kMalformed), {}},
      {"a malformed point reply", {F::kBadReply}, true, false, 1, R(msgs::VlmReason::kMalformed), {}},
  };
  for (const Case& c : cases) {
    SCOPED_TRACE(c.name);
    World w(ReplyFormat::kQwen3Vl, c.tweak);
    ASSERT_TRUE(w.ok());
    for (F f : c.faults) w.server->push_fault(f);
    w.instruct(1);
    const std::int64_t stamp = w.send_image();
    const bool got = w.wait_grounding(c.grounding ? 6 : 2.5);
    EXPECT_EQ(got, c.grounding);
    if (got) {
      EXPECT_EQ(w.grounding->source_stamp_ns, stamp);
      EXPECT_EQ(w.grounding->num_points, c.points ? 2 : 0) << "a reply that does not parse carries no points";
      EXPECT_GT(w.grounding->reply_length, 0u) << "the reply goes to pointactd, which says why it refuses it";
    }
    const msgs::VlmHealth h = w.health_after(0.1);
    EXPECT_EQ(w.server->chat_requests(), c.attempts);
    EXPECT_EQ(h.reasons & c.reasons, c.reasons) << "reasons " << h.reasons << ": " << h.detail;
    // Fault only when the request ended without a reply; a reply after retries, or a bad one, is degraded.
    const bool replied = c.grounding;
    EXPECT_EQ(h.state, static_cast<std::uint8_t>(replied ? msgs::VlmState::kDegraded : msgs::VlmState::kFault));
    EXPECT_NE(h.detail[0], 0);
  }
}

TEST(Bridge, ANewEpisodeAbandonsTheRequestInFlight) {
  World w(ReplyFormat::kQwen3Vl, {}, 5.0);
  ASSERT_TRUE(w.ok());
  w.server->push_fault(rig::VlmFault::kLatency);  // episode 1's answer would take 5 s
  w.instruct(1);
  w.send_image(60);
  std::this_thread::sleep_for(std::chrono::milliseconds(300));
  ASSERT_EQ(w.server->chat_requests(), 1);
  const auto t0 = std::chrono::steady_clock::now();
  w.instruct(2, "put the plate on the cube");
  const std::int64_t stamp2 = w.send_image(120);
  ASSERT_TRUE(w.wait_grounding(5));
  const double took = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  EXPECT_EQ(w.grounding->episode_id, 2u) << "a grounding for the abandoned episode was published";
  EXPECT_EQ(w.grounding->source_stamp_ns, stamp2);
  EXPECT_LT(took, 1.5) << "the new episode waited for the old request";
  EXPECT_EQ(w.server->hangups(), 1) << "the old request was not abandoned (the server never saw the hang-up)";
  EXPECT_FALSE(w.wait_grounding(1.0)) << "a second grounding (the old episode's?) arrived";
  EXPECT_EQ(w.bridge->stats().cancelled, 1u);
}

TEST(Bridge, TheGroundingNamesTheImageItSentNotANewerOne) {
  World w;
  ASSERT_TRUE(w.ok());
  w.server->push_fault(rig::VlmFault::kLatency);  // newer images arrive while the VLM thinks
  w.instruct(1);
  const std::int64_t sent = w.send_image(40);
  std::this_thread::sleep_for(std::chrono::milliseconds(300));
  const std::int64_t newer = w.send_image(200);
  ASSERT_TRUE(w.wait_grounding(5));
  EXPECT_EQ(w.grounding->source_stamp_ns, sent);
  EXPECT_NE(w.grounding->source_stamp_ns, newer);
  // And the server really got that image (the dark one), not the newer bright one.
  const rig::VlmRequestSeen seen = w.server->last_request();
  ASSERT_EQ(seen.rgb.size(), static_cast<std::size_t>(kW) * kH * 3);
  EXPECT_LT(std::abs(int{seen.rgb[0]} - 40), 20) << int{seen.rgb[0]};
}

TEST(Bridge, PointactdAskingAgainStartsANewRequestAtMostEveryInterval) {
  World w;
  ASSERT_TRUE(w.ok());
  w.instruct(5);
  w.send_image();
  ASSERT_TRUE(w.wait_grounding(5));
  ASSERT_EQ(w.server->chat_requests(), 1);
  msgs::Health h{};
  h.episode_id = 5;
  h.grounding_request = 0;  // satisfied: nothing more
  for (int i = 0; i < 10; ++i) {
    ASSERT_TRUE(w.health_wr.write(h).is_ok());
    std::this_thread::sleep_for(std::chrono::milliseconds(30));
  }
  EXPECT_EQ(w.server->chat_requests(), 1);
  h.grounding_request = 5;  // the reply was refused, or the grounding went stale
  for (int i = 0; i < 20; ++i) {
    ASSERT_TRUE(w.health_wr.write(h).is_ok());
    std::this_thread::sleep_for(std::chrono::milliseconds(30));
  }
  // Asked again, but no newer image yet: the same picture would get the same answer.
  EXPECT_EQ(w.server->chat_requests(), 1);
  w.send_image(90);
  for (int i = 0; i < 20; ++i) {
    ASSERT_TRUE(w.health_wr.write(h).is_ok());
    std::this_thread::sleep_for(std::chrono::milliseconds(30));
  }
  ASSERT_TRUE(w.wait_grounding(5));
  EXPECT_EQ(w.server->chat_requests(), 2) << "one newer image, one more request";
}

TEST(Bridge, RoundTripThroughTheStandInServer) {
  // Not a timing assert: prints the figure the note reports (sequential episodes, one request each).
  World w;
  ASSERT_TRUE(w.ok());
  for (int e = 1; e <= 20; ++e) {
    w.instruct(static_cast<std::uint64_t>(e));
    w.send_image(static_cast<std::uint8_t>(e * 5));
    ASSERT_TRUE(w.wait_grounding(5)) << e;
  }
  const BridgeStats s = w.bridge->stats();
  EXPECT_EQ(s.groundings, 20u);
  std::printf("round trip through pointact-vlm and the stand-in server: p50 %.2f ms, p99 %.2f ms (%lld requests)\n",
              static_cast<double>(s.round_trip.percentile(50)) / 1e6,
              static_cast<double>(s.round_trip.percentile(99)) / 1e6, static_cast<long long>(s.round_trip.count()));
}

}  // namespace
}  // namespace pointact::vlm
