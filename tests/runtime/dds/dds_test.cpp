// The typed DDS layer on loopback: a sample written through Writer<T> arrives through Reader<T> on the
// topic its traits name, and a WaitSet wakes once per wake() (never spins on a consumed wake).
#include <gtest/gtest.h>

#include <chrono>
#include <memory>
#include <thread>

#include "pointact/dds/endpoint.h"
#include "pointact/dds/participant.h"
#include "pointact/dds/waitset.h"

namespace pointact::dds {
namespace {

constexpr int kDomain = 78;  // 78..80: private to this test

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

}  // namespace
}  // namespace pointact::dds
