// The demonstrations agree with pointactd (issue 13, item 7): replaying a collected episode's recorded
// inputs through the real Pipeline::tick — the instruction, the oracle's grounding (normalised pixels)
// with the saved depth frame, every recorded robot state and VL frame — gives, at every step, the d
// the dataset recorded (≤ 1 mm) and the same sub-goal. The dataset comes from `pointact-rig collect
// --save-depth` (POINTACT_DEMO_DATA), the head from the smoke checkpoint (POINTACT_DEMO_MODEL).
#include <gtest/gtest.h>

#include <cmath>
#include <cstdlib>
#include <memory>
#include <string>

#include "pointact/kernels/isa.h"
#include "pointact/models/device_model.h"
#include "pointact/models/safetensors.h"
#include "pointact/pipeline/pipeline.h"
#include "pointact/rig/episode_setup.h"
#include "pointact/rig/scene.h"
#include "pointact/sensors/png_io.h"

namespace pointact {
namespace {

std::string env(const char* name) {
  const char* v = std::getenv(name);
  return v != nullptr ? v : "";
}

template <class T>
const T* data_of(const models::SafetensorsFile& f, const char* name, models::DType dtype) {
  const models::TensorView* t = f.find(name);
  EXPECT_NE(t, nullptr) << name;
  if (t == nullptr) return nullptr;
  EXPECT_EQ(t->dtype, dtype) << name;
  return static_cast<const T*>(t->data);
}

TEST(CollectAgreement, PipelineRecomputesTheRecordedDisplacementAtEveryStep) {
  const std::string dir = env("POINTACT_DEMO_DATA"), model_path = env("POINTACT_DEMO_MODEL");
  ASSERT_FALSE(dir.empty() || model_path.empty()) << "ctest sets POINTACT_DEMO_DATA and POINTACT_DEMO_MODEL";
  std::string err;
  auto data = models::SafetensorsFile::open(dir + "/data.safetensors", &err);
  ASSERT_TRUE(data) << err;
  using models::DType;
  const models::TensorView* vlt = data->find("vl_features");
  ASSERT_NE(vlt, nullptr);
  const int L = static_cast<int>(vlt->shape[1]), W = static_cast<int>(vlt->shape[2]);
  const std::int64_t N = data->find("observation.state")->shape[0];
  const float* state = data_of<float>(*data, "observation.state", DType::kF32);
  const float* disp = data_of<float>(*data, "displacement", DType::kF32);
  const std::int8_t* subgoal = data_of<std::int8_t>(*data, "subgoal", DType::kI8);
  const std::int32_t* episode = data_of<std::int32_t>(*data, "episode_index", DType::kI32);
  const std::int32_t* vl_frame = data_of<std::int32_t>(*data, "vl_frame", DType::kI32);
  const float* vl = data_of<float>(*data, "vl_features", DType::kF32);
  const std::int8_t* img = data_of<std::int8_t>(*data, "image_mask", DType::kI8);
  const std::int8_t* att = data_of<std::int8_t>(*data, "attention_mask", DType::kI8);
  const float* uv = data_of<float>(*data, "grounding_uv", DType::kF32);
  ASSERT_TRUE(state && disp && subgoal && episode && vl_frame && vl && img && att && uv);

  models::DeviceModel model;
  Status st = models::open_device_model(model_path, &model);
  ASSERT_TRUE(st.is_ok()) << st.message();
  const geometry::Calibration calib = rig::ground_truth_calibration(rig::make_tabletop_scene());
  const int cw = calib.color.width, ch = calib.color.height;
  int episodes_checked = 0, steps_checked = 0, switches = 0;
  double worst_mm = 0;
  for (std::int64_t first = 0; first < N;) {
    const int e = episode[first];
    std::int64_t last = first;
    while (last + 1 < N && episode[last + 1] == e) ++last;
    // A fresh pipeline per episode, on a fake clock advanced 100 ms per tick.
    struct Fake {
      std::int64_t now = 1'800'000'000'000'000'000LL, mono = 1;
    } fake;
    core::Clock clock;
    clock.ctx = &fake;
    clock.now_fn = [](void* p) { return static_cast<Fake*>(p)->now; };
    clock.monotonic_fn = [](void* p) { return static_cast<Fake*>(p)->mono += 1000; };
    pipeline::PipelineConfig cfg;
    cfg.subgoal = rig::rig_subgoal_config();
    cfg.envelope.max_step_translation_m = 1.0;  // d is what is checked, not the (smoke-trained) chunk
    cfg.envelope.max_speed_mps = 10.0;
    for (int k = 0; k < 3; ++k) cfg.envelope.workspace_min_m[k] = -10, cfg.envelope.workspace_max_m[k] = 10;
    std::unique_ptr<models::Gr00tHead> head;
    st = models::Gr00tHead::load(model, kernels::detect_isa_support().best(), L, 1, models::Precision::kFp32, &head);
    ASSERT_TRUE(st.is_ok()) << st.message();
    kernels::ThreadPool pool(1);
    std::unique_ptr<pipeline::Pipeline> pipe;
    st = pipeline::Pipeline::create(cfg, calib, std::move(head), model.info.normalization, &pool, clock, &pipe);
    ASSERT_TRUE(st.is_ok()) << st.message();
    sensors::DepthHistory depth(4, cw, ch);
    char name[64];
    std::snprintf(name, sizeof name, "/depth_%05d.png", e);
    st = sensors::read_png_z16(dir + name, cw, ch, depth.begin_write());
    ASSERT_TRUE(st.is_ok()) << st.message();
    const std::int64_t frame_stamp = fake.now - 20'000'000;
    depth.end_write(frame_stamp);
    pipeline::Instruction ins;
    ins.episode_id = static_cast<std::uint64_t>(e) + 1;
    auto g = std::make_unique<pipeline::Grounding>();
    g->source_stamp_ns = frame_stamp;
    g->episode_id = ins.episode_id;
    g->image_width = static_cast<std::uint32_t>(cw);
    g->image_height = static_cast<std::uint32_t>(ch);
    g->coord_mode = static_cast<std::uint8_t>(pipeline::CoordMode::kNormalized1000);
    g->num_points = 2;
    g->points[0] = {uv[4 * e + 0], uv[4 * e + 1], static_cast<std::uint8_t>(pipeline::PointRole::kTarget)};
    g->points[1] = {uv[4 * e + 2], uv[4 * e + 3], static_cast<std::uint8_t>(pipeline::PointRole::kPlacement)};
    pipeline::VlFeaturesFrame features;
    pipeline::reserve_vl_frame(L, W, &features);
    auto report = std::make_unique<pipeline::TickReport>();
    for (std::int64_t i = first; i <= last; ++i) {
      pipeline::RobotState s;
      s.stamp_ns = fake.now - 5'000'000;
      const float* x = state + 8 * i;
      for (int k = 0; k < 3; ++k) s.tcp_position_m[k] = x[k], s.tcp_rotvec_rad[k] = x[3 + k];
      s.finger_width_m[0] = x[6];
      s.finger_width_m[1] = x[7];
      const std::int32_t f = vl_frame[i];
      int n = 0;
      while (n < L && att[static_cast<std::int64_t>(f) * L + n] != 0) ++n;  // the tokens a backbone sends
      features.valid = true;
      features.stamp_ns = fake.now - 10'000'000;
      features.episode_id = ins.episode_id;
      features.sample_id = static_cast<std::uint64_t>(i) + 1;
      features.num_tokens = n;
      features.width = W;
      for (int t = 0; t < n; ++t) {
        features.image_mask[t] = static_cast<std::uint8_t>(img[static_cast<std::int64_t>(f) * L + t]);
        features.attention_mask[t] = 1;
      }
      std::copy(vl + static_cast<std::int64_t>(f) * L * W, vl + static_cast<std::int64_t>(f) * L * W + n * W,
                features.data.begin());
      pipeline::TickInputs in;
      in.state = &s;
      in.instruction = &ins;
      in.new_grounding = i == first ? g.get() : nullptr;
      in.features = &features;
      in.depth = &depth;
      pipe->tick(in, report.get());
      ASSERT_TRUE(report->has_targets) << "episode " << e << " step " << i - first << ": " << report->detail;
      ASSERT_TRUE(report->motion) << "episode " << e << " step " << i - first << ": " << report->detail;
      // d as the tick formed it (published with the chunk, motion or hold).
      for (int k = 0; k < 3; ++k) {
        const double diff_mm = 1e3 * std::fabs(report->chunk.displacement_m[k] - disp[3 * i + k]);
        worst_mm = std::max(worst_mm, diff_mm);
        ASSERT_LE(diff_mm, 1.0) << "episode " << e << " step " << i - first << " axis " << k;
      }
      ASSERT_EQ(static_cast<int>(report->subgoal), subgoal[i]) << "episode " << e << " step " << i - first;
      switches += report->subgoal_switched ? 1 : 0;
      ++steps_checked;
      fake.now += 100'000'000;
    }
    ++episodes_checked;
    first = last + 1;
  }
  EXPECT_GE(episodes_checked, 2);
  EXPECT_EQ(switches, episodes_checked) << "every demonstration switches to the placement once";
  std::printf("checked %d steps of %d episodes: worst |d_pipeline - d_dataset| %.4f mm\n", steps_checked,
              episodes_checked, worst_mm);
}

}  // namespace
}  // namespace pointact
