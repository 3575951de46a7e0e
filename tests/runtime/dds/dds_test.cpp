// The typed DDS layer on loopback: a sample written through Writer<T> arrives through Reader<T> on the
// topic its traits name, and a WaitSet wakes once per wake() (never spins on a consumed wake).
#include <arpa/inet.h>
#include <gtest/gtest.h>
#include <netinet/in.h>

#include <chrono>
#include <cstdio>
#include <memory>
#include <thread>
#include <vector>

#include "pointact/dds/endpoint.h"
#include "pointact/dds/loopback_confine.h"
#include "pointact/dds/participant.h"
#include "pointact/dds/waitset.h"

namespace pointact::dds {
namespace {

constexpr int kDomain = 78;  // 78..81 and 85: private to this test

// A participant on the loopback profile, or a test failure naming Cyclone's error.
void loopback(int domain, Participant* pp) {
  DdsSettings s;
  s.domain_id = domain;
  s.profile = "loopback";
  const Status st = pp->create(s);
  ASSERT_TRUE(st.is_ok()) << st.message();
}

TEST(DdsTyped, AWrittenSampleIsTakenOnItsTraitsTopicAndTheWaitSetSeesIt) {
  Participant pp;
  ASSERT_NO_FATAL_FAILURE(loopback(kDomain, &pp));
  Writer<msgs::RobotState> w;
  Reader<msgs::RobotState> r;
  ASSERT_TRUE(w.create(pp.handle()).is_ok());
  ASSERT_TRUE(r.create(pp.handle()).is_ok());
  WaitSet ws;
  ASSERT_TRUE(ws.create(pp.handle()).is_ok());
  ASSERT_TRUE(ws.attach(r).is_ok());
  msgs::RobotState out{};
  out.stamp_ns = 1234;
  out.tcp_position_m[2] = 0.3;
  out.flags = msgs::kRobotFlagEstop;
  msgs::RobotState in{};
  bool taken = false;
  for (int i = 0; i < 200 && !taken; ++i) {  // until the reader has matched the writer
    ASSERT_TRUE(w.write(out).is_ok());
    if (ws.wait(50'000'000) == WaitSet::Woke::kData) taken = r.take(&in);
  }
  ASSERT_TRUE(taken) << "no sample on " << TopicTraits<msgs::RobotState>::kName;
  EXPECT_EQ(in.stamp_ns, 1234);
  EXPECT_EQ(in.tcp_position_m[2], 0.3);
  EXPECT_EQ(in.flags, msgs::kRobotFlagEstop);
  EXPECT_FALSE(r.take(&in)) << "keep-last 1: nothing new";
}

// A monitor (the soak's observer) must see every sample even when it takes late; pointact's own
// readers keep only the newest. Grounding: reliable and volatile, and no other test of this domain uses it.
TEST(DdsTyped, AMonitorKeepsEverySampleOldestFirstWhileAPlainReaderKeepsTheNewest) {
  Participant pp;
  ASSERT_NO_FATAL_FAILURE(loopback(kDomain, &pp));
  Writer<msgs::Grounding> w;
  Reader<msgs::Grounding> plain, monitor;
  ASSERT_TRUE(w.create(pp.handle()).is_ok());
  ASSERT_TRUE(plain.create(pp.handle()).is_ok());
  ASSERT_TRUE(monitor.create_monitor(pp.handle(), 8).is_ok());
  for (int i = 0; i < 200 && (plain.matched_writers() == 0 || monitor.matched_writers() == 0); ++i) {
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
  ASSERT_GT(monitor.matched_writers(), 0);
  auto g = std::make_unique<msgs::Grounding>();
  for (std::uint64_t e = 1; e <= 5; ++e) {  // written before either reader takes anything
    g->episode_id = e;
    ASSERT_TRUE(w.write(*g).is_ok());
  }
  std::vector<std::uint64_t> seen;
  for (int i = 0; i < 100 && seen.size() < 5; ++i) {
    while (monitor.take(g.get())) seen.push_back(g->episode_id);
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
  EXPECT_EQ(seen, (std::vector<std::uint64_t>{1, 2, 3, 4, 5}));
  EXPECT_FALSE(monitor.take(g.get())) << "nothing more";
  ASSERT_TRUE(plain.take(g.get()));
  EXPECT_EQ(g->episode_id, 5u) << "keep-last 1: the newest";
  EXPECT_FALSE(plain.take(g.get()));
}

// Cyclone 0.10 binds receive sockets to 0.0.0.0 even with NetworkInterface lo; the loopback profile
// must leave none of the domain's sockets reachable from another interface.
TEST(DdsLoopback, EverySocketOfTheDomainIsOn127001OrBoundToTheLoDevice) {
  const DomainPorts ports = domain_ports(kDomain + 3);
  ASSERT_EQ(ports.first, 7400 + 250 * (kDomain + 3));
  ASSERT_EQ(ports.last, ports.first + 249);
  Participant pp;
  ASSERT_NO_FATAL_FAILURE(loopback(kDomain + 3, &pp));
  int receive_any = 0;
  int in_domain = 0;
  for (const UdpSocket& s : list_udp_sockets()) {
    if (s.port < ports.first || s.port > ports.last) {
      // Transmit sockets get ephemeral ports; they must still be on 127.0.0.1.
      if (s.addr != INADDR_ANY) {
        EXPECT_EQ(s.addr, INADDR_LOOPBACK) << "UDP port " << s.port;
      }
      continue;
    }
    ++in_domain;
    if (s.addr == INADDR_ANY) {
      ++receive_any;
      if (!s.device_known) {
        // qemu-user (the aarch64 suite) applies SO_BINDTODEVICE but cannot read it back.
        std::printf("UDP 0.0.0.0:%u: the bound device cannot be read here (an emulator?)\n", s.port);
        continue;
      }
      EXPECT_EQ(s.device, "lo") << "UDP 0.0.0.0:" << s.port << " accepts datagrams from every interface";
    } else {
      EXPECT_EQ(s.addr, INADDR_LOOPBACK) << "UDP port " << s.port;
    }
  }
  EXPECT_GE(in_domain, 2) << "discovery and data receive sockets";
  EXPECT_EQ(receive_any, pp.loopback_sockets()) << "every 0.0.0.0 socket was confined by create()";
  EXPECT_GE(receive_any, 1) << "Cyclone 0.10 binds receive sockets to 0.0.0.0; if it no longer does, update "
                               "loopback_confine.h";
}

TEST(DdsLoopback, OtherProfilesAreLeftAsCycloneBindsThem) {
  Participant pp;
  DdsSettings s;
  s.domain_id = kDomain + 3;
  s.profile = "robot";
  const Status st = pp.create(s);
  if (!st.is_ok()) GTEST_SKIP() << "no robot-profile participant here: " << st.message();
  EXPECT_EQ(pp.loopback_sockets(), 0);
  const DomainPorts ports = domain_ports(kDomain + 3);
  for (const UdpSocket& u : list_udp_sockets()) {
    if (u.port >= ports.first && u.port <= ports.last) {
      EXPECT_NE(u.device, "lo") << "UDP port " << u.port;
    }
  }
}

TEST(DdsTyped, WakeEndsOneWaitAndIsThenCleared) {
  Participant pp;
  ASSERT_NO_FATAL_FAILURE(loopback(kDomain + 1, &pp));
  WaitSet ws;
  ASSERT_TRUE(ws.create(pp.handle()).is_ok());
  EXPECT_FALSE(ws.woken());
  ws.wake();
  EXPECT_TRUE(ws.woken());
  EXPECT_EQ(ws.wait(5'000'000'000), WaitSet::Woke::kTimeoutOrWake);  // returns at once: woken
  EXPECT_FALSE(ws.woken()) << "a consumed wake would keep every later wait() from blocking";
  // A wait-set created again (a source restarted) starts with no conditions left over.
  ASSERT_TRUE(ws.create(pp.handle()).is_ok());
  EXPECT_FALSE(ws.woken());
}

TEST(DdsTyped, AnEndpointWithoutATopicNameIsRefused) {
  Participant pp;
  ASSERT_NO_FATAL_FAILURE(loopback(kDomain + 2, &pp));
  Reader<msgs::RosImage> images;  // camera images have no default topic: the caller must name it
  const Status st = images.create(pp.handle());
  EXPECT_EQ(st.code(), StatusCode::kInvalidArgument);
  EXPECT_NE(std::string(st.message()).find("needs a topic name"), std::string::npos) << st.message();
}

// action_chunk carries a deadline and a liveliness lease: a reader asking for a shorter deadline than
// pointactd offers does not match (so the QoS is really on the wire), one asking for a longer one does.
TEST(DdsTyped, TheChunkWritersDeadlineAndLeaseDecideWhoMatches) {
  Participant pp;
  ASSERT_NO_FATAL_FAILURE(loopback(85, &pp));
  constexpr std::int64_t kMs = 1'000'000;
  Writer<msgs::ActionChunk> w;
  ASSERT_TRUE(w.create(pp.handle(), LivenessQos{250 * kMs, 250 * kMs}).is_ok());
  Reader<msgs::ActionChunk> stricter, looser;
  ASSERT_TRUE(stricter.create(pp.handle(), LivenessQos{100 * kMs, 300 * kMs}).is_ok());
  ASSERT_TRUE(looser.create(pp.handle(), LivenessQos{300 * kMs, 300 * kMs}).is_ok());
  for (int i = 0; i < 200 && looser.matched_writers() == 0; ++i)
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  EXPECT_EQ(looser.matched_writers(), 1);
  EXPECT_EQ(stricter.matched_writers(), 0);
  dds_requested_incompatible_qos_status_t inc{};
  ASSERT_EQ(dds_get_requested_incompatible_qos_status(stricter.handle(), &inc), DDS_RETCODE_OK);
  EXPECT_GE(inc.total_count, 1u);
  EXPECT_EQ(inc.last_policy_id, static_cast<std::uint32_t>(DDS_DEADLINE_QOS_POLICY_ID));
}

}  // namespace
}  // namespace pointact::dds
