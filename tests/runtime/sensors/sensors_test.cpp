#include <gtest/gtest.h>

#include <cstdint>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <thread>
#include <vector>

#include "pointact/sensors/depth_history.h"
#include "pointact/sensors/jpeg_encoder.h"
#include "pointact/sensors/png_io.h"
#include "pointact/sensors/replay_folder.h"
#include "pointact/sensors/sensor_source.h"

namespace pointact::sensors {
namespace {

std::string tmp(const std::string& name) {
  std::string d = std::string(::testing::TempDir()) + "/pointact_sensors_" + name;
  std::filesystem::remove_all(d);
  std::filesystem::create_directories(d);
  return d;
}

void put(DepthHistory& h, std::int64_t stamp, std::uint16_t value) {
  std::uint16_t* p = h.begin_write();
  for (int i = 0; i < h.width() * h.height(); ++i) p[i] = value;
  h.end_write(stamp);
}

TEST(DepthHistory, CopiesTheFrameNearestTheStampWithinTolerance) {
  DepthHistory h(4, 3, 2);
  std::vector<std::uint16_t> out(6);
  std::int64_t found = 0;
  EXPECT_FALSE(h.copy_nearest(100, 10, out.data(), &found));
  EXPECT_EQ(found, 0);
  put(h, 100, 1);
  put(h, 133, 2);
  put(h, 166, 3);
  ASSERT_TRUE(h.copy_nearest(140, 10, out.data(), &found));
  EXPECT_EQ(found, 133);
  EXPECT_EQ(out[5], 2);
  EXPECT_FALSE(h.copy_nearest(300, 20, out.data(), &found));  // nearest is 166: too far
  EXPECT_EQ(found, 166);
  put(h, 200, 4);
  put(h, 233, 5);  // overwrites the oldest (100)
  EXPECT_FALSE(h.copy_nearest(100, 10, out.data(), &found));
  EXPECT_EQ(h.newest_stamp_ns(), 233);
}

TEST(DepthHistory, AHostileQueryStampFindsNothingInsteadOfOverflowing) {
  DepthHistory h(4, 3, 2);
  std::vector<std::uint16_t> out(6);
  std::int64_t found = 0;
  put(h, 1'700'000'000'000'000'000, 1);
  put(h, -5, 2);  // a stamp no source lets through, but the history must still not wrap
  for (const std::int64_t q : {INT64_MIN, INT64_MAX, INT64_MIN + 1}) {
    EXPECT_FALSE(h.copy_nearest(q, 1'000'000, out.data(), &found)) << q;
  }
  ASSERT_TRUE(h.copy_nearest(1'700'000'000'000'000'100, 1'000, out.data(), &found));
  EXPECT_EQ(out[0], 1);
}

TEST(DepthHistory, ConcurrentWriterNeverYieldsAMixedFrame) {
  DepthHistory h(3, 64, 48);
  std::atomic<bool> done{false};
  std::thread w([&] {
    for (int i = 1; i <= 3000; ++i) put(h, i * 10, static_cast<std::uint16_t>(i));
    done = true;
  });
  std::vector<std::uint16_t> out(64 * 48);
  while (!done) {
    std::int64_t found = 0;
    const std::int64_t want = h.newest_stamp_ns();
    if (want == 0 || !h.copy_nearest(want, 1000, out.data(), &found)) continue;
    ASSERT_EQ(out.front(), out.back());
    ASSERT_EQ(out.front() * 10, found);  // the pixels belong to the stamp reported
  }
  w.join();
}

TEST(PngIo, Z16AndRgb8RoundTripAndSizeChecks) {
  const std::string d = tmp("png");
  std::vector<std::uint16_t> z(5 * 3);
  for (std::size_t i = 0; i < z.size(); ++i) z[i] = static_cast<std::uint16_t>(i * 4099 + 1);
  ASSERT_TRUE(write_png_z16(d + "/z.png", 5, 3, z.data()).is_ok());
  std::vector<std::uint16_t> z2(z.size());
  ASSERT_TRUE(read_png_z16(d + "/z.png", 5, 3, z2.data()).is_ok());
  EXPECT_EQ(z, z2);
  std::vector<std::uint8_t> c(5 * 3 * 3);
  for (std::size_t i = 0; i < c.size(); ++i) c[i] = static_cast<std::uint8_t>(i * 7);
  ASSERT_TRUE(write_png_rgb8(d + "/c.png", 5, 3, c.data()).is_ok());
  std::vector<std::uint8_t> c2(c.size());
  ASSERT_TRUE(read_png_rgb8(d + "/c.png", 5, 3, c2.data()).is_ok());
  EXPECT_EQ(c, c2);
  EXPECT_NE(std::string(read_png_z16(d + "/z.png", 6, 3, z2.data()).message()).find("expected 6x3"), std::string::npos);
  EXPECT_NE(std::string(read_png_z16(d + "/c.png", 5, 3, z2.data()).message()).find("16-bit single-channel"),
            std::string::npos);
  std::ofstream(d + "/bad.png") << "not a png";
  EXPECT_NE(std::string(read_png_z16(d + "/bad.png", 5, 3, z2.data()).message()).find("not a PNG"), std::string::npos);
  // A truncated file is an error, not a partial frame.
  std::ifstream in(d + "/z.png", std::ios::binary);
  std::string bytes((std::istreambuf_iterator<char>(in)), {});
  std::ofstream(d + "/trunc.png", std::ios::binary) << bytes.substr(0, bytes.size() / 2);
  EXPECT_FALSE(read_png_z16(d + "/trunc.png", 5, 3, z2.data()).is_ok());
}

TEST(Jpeg, EncodesIntoTheFixedBufferAndRefusesOverflow) {
  std::vector<std::uint8_t> rgb(64 * 48 * 3);
  for (std::size_t i = 0; i < rgb.size(); ++i) rgb[i] = static_cast<std::uint8_t>((i * 131) ^ (i >> 5));
  std::vector<std::uint8_t> out(200000);
  std::size_t n = 0;
  const Status st = encode_jpeg(rgb.data(), 64, 48, 85, out.data(), out.size(), &n);
  ASSERT_TRUE(st.is_ok()) << st.message();
  ASSERT_GT(n, 100u);
  EXPECT_EQ(out[0], 0xFF);
  EXPECT_EQ(out[1], 0xD8);  // SOI
  EXPECT_EQ(out[n - 2], 0xFF);
  EXPECT_EQ(out[n - 1], 0xD9);  // EOI
  const Status small = encode_jpeg(rgb.data(), 64, 48, 85, out.data(), 300, &n);
  EXPECT_FALSE(small.is_ok());
  EXPECT_EQ(n, 0u);
  EXPECT_NE(std::string(small.message()).find("larger than"), std::string::npos) << small.message();
}

TEST(ReplayFolder, IndexErrorsNameTheLineAndTheProblem) {
  const std::string d = tmp("replay");
  std::string err;
  std::vector<ReplayFrame> f;
  EXPECT_NE(std::string(read_replay_index(d, &f).message()).find("frames.csv: cannot open"), std::string::npos);
  std::ofstream(d + "/frames.csv") << "stamp,depth\n";
  EXPECT_NE(std::string(read_replay_index(d, &f).message()).find(":1: expected the header"), std::string::npos);
  std::ofstream(d + "/a.png") << "x";
  std::ofstream(d + "/frames.csv") << "stamp_ns,depth,color\n100,a.png,a.png\n90,a.png,a.png\n";
  EXPECT_NE(std::string(read_replay_index(d, &f).message()).find(":3: stamp_ns must increase"), std::string::npos);
  std::ofstream(d + "/frames.csv") << "stamp_ns,depth,color\n100,a.png,missing.png\n";
  EXPECT_NE(std::string(read_replay_index(d, &f).message()).find("does not exist"), std::string::npos);
  std::ofstream(d + "/frames.csv") << "stamp_ns,depth,color\nabc,a.png,a.png\n";
  EXPECT_NE(std::string(read_replay_index(d, &f).message()).find("positive integer"), std::string::npos);
  std::ofstream(d + "/frames.csv") << "stamp_ns,depth,color\n100,a.png,a.png\n200,a.png,a.png\n";
  EXPECT_TRUE(read_replay_index(d, &f).is_ok());
  EXPECT_EQ(f.size(), 2u);
}

TEST(ReplaySource, PlaysFramesWithRebasedStampsIntoTheHistory) {
  const std::string d = tmp("replay_play");
  std::filesystem::create_directories(d + "/depth");
  std::filesystem::create_directories(d + "/color");
  std::vector<ReplayFrame> frames;
  for (int i = 0; i < 3; ++i) {
    std::vector<std::uint16_t> z(8 * 4, static_cast<std::uint16_t>(500 + i));
    std::vector<std::uint8_t> c(8 * 4 * 3, static_cast<std::uint8_t>(i));
    const std::string n = std::to_string(i) + ".png";
    ASSERT_TRUE(write_png_z16(d + "/depth/" + n, 8, 4, z.data()).is_ok());
    ASSERT_TRUE(write_png_rgb8(d + "/color/" + n, 8, 4, c.data()).is_ok());
    frames.push_back({1000 + i * 10'000'000LL, "depth/" + n, "color/" + n});
  }
  ASSERT_TRUE(write_replay_index(d, frames).is_ok());
  geometry::Intrinsics k;
  k.width = 8;
  k.height = 4;
  ReplaySettings s;
  s.folder = d;
  s.loop = false;
  std::unique_ptr<SensorSource> src;
  const Status made = make_replay_source(s, k, &src);
  ASSERT_TRUE(made.is_ok()) << made.message();
  DepthHistory h(4, 8, 4);
  core::TripleBuffer<ColorFrame> color;
  for (int i = 0; i < 3; ++i) color.slot(i).rgb.resize(8 * 4 * 3);
  const Status started = src->start({&h, &color});
  ASSERT_TRUE(started.is_ok()) << started.message();
  for (int i = 0; i < 200 && src->counters().frames.load() < 3; ++i)
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
  src->stop();
  EXPECT_EQ(src->counters().frames.load(), 3u);
  std::vector<std::uint16_t> out(32);
  std::int64_t found = 0;
  ASSERT_TRUE(h.copy_nearest(h.newest_stamp_ns(), 0, out.data(), &found));
  EXPECT_EQ(out[0], 502);
  ASSERT_TRUE(
      h.copy_nearest(h.newest_stamp_ns() - 20'000'000, 1'000'000, out.data(), &found));  // recorded spacing kept
  EXPECT_EQ(out[0], 500);
  ASSERT_TRUE(color.update());
  EXPECT_EQ(color.front().stamp_ns, h.newest_stamp_ns());
  // A calibration of another size is refused at start-up.
  k.width = 16;
  std::unique_ptr<SensorSource> refused;
  const Status st = make_replay_source(s, k, &refused);
  EXPECT_FALSE(st.is_ok());
  EXPECT_EQ(refused, nullptr);
  EXPECT_NE(std::string(st.message()).find("calibration's color stream is 16x4"), std::string::npos) << st.message();
}

}  // namespace
}  // namespace pointact::sensors
