// The realsense-ros camera over DDS as pointactd's sensor source, fed by a real writer on loopback: a
// frame whose header stamp is not a time never reaches the depth history, and a CameraInfo that
// disagrees with the calibration blocks depth (block) or is only reported (warn).
#include <gtest/gtest.h>

#include <chrono>
#include <climits>
#include <cstdint>
#include <functional>
#include <string>
#include <thread>
#include <vector>

#include "pointact/dds/participant.h"
#include "pointact/dds/pointactd_peer.h"
#include "pointact/dds_camera/dds_camera_source.h"

namespace pointact::dds_camera {
namespace {

constexpr int kW = 8, kH = 6;

geometry::Intrinsics intrinsics() {
  geometry::Intrinsics k;
  k.width = kW;
  k.height = kH;
  k.fx = k.fy = 10;
  k.ppx = 4;
  k.ppy = 3;
  return k;
}

struct Camera {
  dds::Participant pp;
  dds::CameraPublisher pub;
  sensors::DepthHistory depth{4, kW, kH};
  std::unique_ptr<sensors::SensorSource> source;
  std::vector<std::uint16_t> pixels = std::vector<std::uint16_t>(kW * kH, 500);
  char enc[8] = "16UC1", plumb[16] = "plumb_bob", frame[8] = "cam";
  double d[5] = {};

  explicit Camera(int domain, bool block_on_mismatch = true) {
    dds::DdsSettings s;
    s.domain_id = domain;
    Status st = pp.create(s);
    EXPECT_TRUE(st.is_ok()) << st.message();
    if (!st.is_ok()) return;
    st = pub.create(pp.handle());
    EXPECT_TRUE(st.is_ok()) << st.message();
    DdsCameraSettings settings;
    settings.block_on_info_mismatch = block_on_mismatch;
    st = make_dds_camera_source(settings, static_cast<int>(pp.handle()), intrinsics(), &source);
    EXPECT_TRUE(st.is_ok()) << st.message();
    if (st.is_ok()) st = source->start(sensors::SensorSink{&depth, nullptr});
    EXPECT_TRUE(st.is_ok()) << st.message();
  }
  ~Camera() {
    if (source) source->stop();
  }
  void depth_frame(std::int32_t sec, std::uint32_t nanosec) {
    msgs::RosImage img{};
    img.header.stamp.sec = sec;
    img.header.stamp.nanosec = nanosec;
    img.header.frame_id = frame;
    img.width = kW;
    img.height = kH;
    img.encoding = enc;
    img.step = kW * 2;
    img.data._buffer = reinterpret_cast<std::uint8_t*>(pixels.data());
    img.data._length = img.data._maximum = img.step * kH;
    img.data._release = false;
    ASSERT_TRUE(pub.depth.write(img).is_ok());
  }
  void info(double fx) {
    msgs::RosCameraInfo ci{};
    ci.header.frame_id = frame;
    ci.width = kW;
    ci.height = kH;
    ci.distortion_model = plumb;
    ci.d._buffer = d;
    ci.d._length = ci.d._maximum = 5;
    ci.d._release = false;
    const geometry::Intrinsics k = intrinsics();
    ci.k[0] = fx, ci.k[2] = k.ppx, ci.k[4] = k.fy, ci.k[5] = k.ppy, ci.k[8] = 1;
    ASSERT_TRUE(pub.info.write(ci).is_ok());
  }
  // Repeats `send` until `done` holds (the reader matches the writer after a few ms), at most 5 s.
  bool until(const std::function<void()>& send, const std::function<bool()>& done) {
    for (int i = 0; i < 250; ++i) {
      send();
      std::this_thread::sleep_for(std::chrono::milliseconds(20));
      if (done()) return true;
    }
    return false;
  }
  std::uint64_t rejected() const { return source->counters().rejected.load(); }
  std::uint64_t frames() const { return source->counters().frames.load(); }
};

TEST(DdsCamera, AFrameStampedWithNoTimeNeverReachesTheDepthHistory) {
  Camera cam(87);
  ASSERT_TRUE(cam.source);
  const struct {
    std::int32_t sec;
    std::uint32_t nanosec;
  } hostile[] = {{1'700'000'000, 1'000'000'000u}, {1'700'000'000, UINT32_MAX}, {INT32_MIN, 0}, {-1, 999'999'999u}};
  for (const auto& h : hostile) {
    const std::uint64_t before = cam.rejected();
    ASSERT_TRUE(cam.until([&] { cam.depth_frame(h.sec, h.nanosec); }, [&] { return cam.rejected() > before; }))
        << h.sec << " s " << h.nanosec << " ns was neither taken nor refused";
    EXPECT_NE(cam.source->last_problem().find("is not a time"), std::string::npos) << cam.source->last_problem();
  }
  EXPECT_EQ(cam.frames(), 0u);
  EXPECT_EQ(cam.depth.newest_stamp_ns(), 0);
  ASSERT_TRUE(cam.until([&] { cam.depth_frame(1'700'000'000, 5); }, [&] { return cam.frames() > 0; }));
  EXPECT_EQ(cam.depth.newest_stamp_ns(), 1'700'000'000'000'000'005);
}

TEST(DdsCamera, ACameraInfoThatDisagreesBlocksDepthUntilItAgrees) {
  Camera cam(88);
  ASSERT_TRUE(cam.source);
  // Another camera's fx: depth is refused and the problem names both sides.
  ASSERT_TRUE(cam.until([&] { cam.info(15); },
                        [&] { return cam.source->last_problem().find("disagrees") != std::string::npos; }));
  const std::string problem = cam.source->last_problem();
  EXPECT_NE(problem.find("fx 15.0"), std::string::npos) << problem;
  EXPECT_NE(problem.find("fx 10.0"), std::string::npos) << problem;
  EXPECT_NE(problem.find("refused until it agrees"), std::string::npos) << problem;
  const std::uint64_t before = cam.rejected();
  ASSERT_TRUE(cam.until([&] { cam.depth_frame(1'700'000'000, 0); }, [&] { return cam.rejected() > before; }));
  EXPECT_EQ(cam.frames(), 0u);
  EXPECT_EQ(cam.depth.newest_stamp_ns(), 0);
  // The right camera_info: depth flows again.
  ASSERT_TRUE(cam.until(
      [&] { cam.info(10); },
      [&] { return cam.source->last_problem().find("agrees with the calibration file again") != std::string::npos; }));
  ASSERT_TRUE(cam.until([&] { cam.depth_frame(1'700'000'001, 0); }, [&] { return cam.frames() > 0; }));
}

TEST(DdsCamera, WarnModeKeepsDepthFlowingAndReportsTheMismatch) {
  Camera cam(87, /*block_on_mismatch=*/false);
  ASSERT_TRUE(cam.source);
  ASSERT_TRUE(cam.until([&] { cam.info(15); },
                        [&] { return cam.source->last_problem().find("disagrees") != std::string::npos; }));
  EXPECT_EQ(cam.source->last_problem().find("refused"), std::string::npos) << cam.source->last_problem();
  ASSERT_TRUE(cam.until([&] { cam.depth_frame(1'700'000'000, 0); }, [&] { return cam.frames() > 0; }));
  EXPECT_EQ(cam.rejected(), 0u);
}

}  // namespace
}  // namespace pointact::dds_camera
