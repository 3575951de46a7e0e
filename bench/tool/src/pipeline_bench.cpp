// pointact-bench pipeline: pointactd's control tick end to end (input checks → lift of a fresh grounding
// → d → spatial MLP + head → unnormalised chunk), split into the pipeline's own stage timers, and the
// spatial path alone (lift + d + MLP) in microseconds. Inputs are synthetic and valid, so every tick moves.
#include <chrono>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <memory>
#include <string>

#include "commands.h"
#include "head_inputs.h"
#include "machine_report.h"
#include "pointact/core/clock.h"
#include "pointact/core/json_writer.h"
#include "pointact/geometry/camera_fixtures.h"
#include "pointact/geometry/lift.h"
#include "pointact/kernels/thread_pool.h"
#include "pointact/models/gr00t_head.h"
#include "pointact/models/safetensors.h"
#include "pointact/pipeline/pipeline.h"
#include "report_io.h"
#include "stats.h"

namespace pointact::bench {
namespace {

geometry::Calibration bench_calibration() {
  geometry::Calibration c;
  c.camera_name = "bench_d435_like";
  c.color = geometry::d435_color_640x480(geometry::DistortionModel::kInverseBrownConrady);
  c.T_base_cam =
      geometry::make_transform(Eigen::AngleAxisd(2.2, Eigen::Vector3d(0, 1, 0.3).normalized()).toRotationMatrix(),
                               Eigen::Vector3d(1.3, 0, 0.55));
  c.base_extrinsic.method = "synthetic (benchmark)";
  return c;
}

double ns_to_us(std::int64_t ns) { return static_cast<double>(ns) / 1e3; }

void write_summary(core::JsonWriter* w, const char* key, const Summary& s) {
  w->begin_object(key);
  w->integer("n", s.n).num("p50", s.p50).num("p90", s.p90).num("p99", s.p99).num("mean", s.mean);
  w->num("min", s.min).num("max", s.max);
  w->end_object();
}

}  // namespace

int run_pipeline(const Options& o) {
  const kernels::IsaChoice isa = kernels::choose_isa_from_env();
  if (isa.error != nullptr) {
    std::fprintf(stderr, "pointact-bench: %s\n", isa.error);
    return 2;
  }
  const MachineFigures machine = measure_machine(isa, o.threads);
  core::JsonWriter w;
  w.begin_object();
  w.str("report", "pointact-bench pipeline");
  write_machine(machine, &w);
  w.begin_array("pipeline");
  std::string md = "Machine: " + machine_line(machine) +
                   "\n\n| model | precision | threads | tick p50 µs | p99 µs | "
                   "checks | grounding (lift) | head | output | spatial path p50 µs (lift + d + MLP) |\n"
                   "|---|---|---|---|---|---|---|---|---|---|\n";
  const geometry::Calibration calib = bench_calibration();
  for (const std::string& ck : o.checkpoints) {
    for (const std::string& prec : o.precisions) {
      for (const int threads : o.threads) {
        std::string err;
        std::fprintf(stderr, "pipeline: loading %s (%s, %d threads) ...\n", ck.c_str(), prec.c_str(), threads);
        auto head = models::Gr00tHead::load(ck, o.embodiment, isa.isa, o.vl_tokens, threads, &err,
                                            prec == "int8" ? models::Precision::kInt8 : models::Precision::kFp32);
        if (!head) {
          std::fprintf(stderr, "pointact-bench pipeline: %s\n", err.c_str());
          return 1;
        }
        const models::Gr00tHeadDims d = head->dims();
        pipeline::Normalization norm;
        std::string norm_source = "device model metadata";
        models::DeviceModel model;
        if (models::open_device_model(ck, &model).is_ok()) {
          norm = model.info.normalization;
        } else {
          // A checkpoint folder: its statistics are per embodiment tag; the timing does not depend on them.
          norm.state_min.assign(8, -1.0);
          norm.state_max.assign(8, 1.0);
          norm.action_min.assign(7, -0.05);
          norm.action_max.assign(7, 0.05);
          norm_source = "synthetic (checkpoint folder)";
        }
        kernels::ThreadPool pool(threads);
        pipeline::PipelineConfig pc;
        // A random-weight head jumps between the statistics' extremes from step to step: widen the step
        // limits so that the benchmark times the motion path (the envelope check still runs on every chunk).
        pc.envelope.max_step_translation_m = 1.0;
        pc.envelope.max_speed_mps = 10.0;
        pc.envelope.max_step_rotation_rad = 3.2;
        pc.envelope.max_rot_speed_radps = 32.0;
        pc.envelope.gripper_min_m = -1.0;
        pc.envelope.gripper_max_m = 1.0;
        // Spatial path alone, on this head's MLP, before the pipeline takes ownership of the head.
        std::vector<std::uint16_t> depth_mm(static_cast<std::size_t>(calib.color.width) * calib.color.height);
        for (int v = 0; v < calib.color.height; ++v) {
          for (int u = 0; u < calib.color.width; ++u) {
            depth_mm[static_cast<std::size_t>(v) * calib.color.width + u] =
                static_cast<std::uint16_t>(800 + (u + 3 * v) % 7);
          }
        }
        geometry::DepthImageView dv{depth_mm.data(), calib.color.width, calib.color.height, calib.color.width,
                                    calib.depth_scale_m};
        std::vector<float> z(static_cast<std::size_t>(d.hidden));
        std::vector<double> spatial_us, lift_us, mlp_us;
        spatial_us.reserve(static_cast<std::size_t>(o.spatial_reps));
        lift_us.reserve(static_cast<std::size_t>(o.spatial_reps));
        mlp_us.reserve(static_cast<std::size_t>(o.spatial_reps));
        double checksum = 0;
        for (int i = 0; i < o.spatial_reps + 50; ++i) {
          const auto t0 = std::chrono::steady_clock::now();
          geometry::LiftResult lr;
          const Eigen::Vector2d uv(200.0 + (i % 200), 240.0);
          if (geometry::lift(uv, dv, calib.color, calib.T_base_cam, pc.depth, &lr) != geometry::GeomStatus::kOk) {
            std::fprintf(stderr, "pointact-bench pipeline: the synthetic lift failed\n");
            return 1;
          }
          const float disp[3] = {static_cast<float>(lr.p_base_m.x() - 0.4), static_cast<float>(lr.p_base_m.y()),
                                 static_cast<float>(lr.p_base_m.z() - 0.3)};
          const auto tl = std::chrono::steady_clock::now();
          head->spatial_embedding(disp, z.data(), &pool);
          const auto t1 = std::chrono::steady_clock::now();
          checksum += z[0];
          if (i >= 50) {
            spatial_us.push_back(std::chrono::duration<double, std::micro>(t1 - t0).count());
            lift_us.push_back(std::chrono::duration<double, std::micro>(tl - t0).count());
            mlp_us.push_back(std::chrono::duration<double, std::micro>(t1 - tl).count());
          }
        }
        const Summary sp = summarize(spatial_us), sl = summarize(lift_us), sm = summarize(mlp_us);

        std::unique_ptr<pipeline::Pipeline> pipe;
        if (const Status st =
                pipeline::Pipeline::create(pc, calib, std::move(head), norm, &pool, core::system_clock(), &pipe);
            !st.is_ok()) {
          std::fprintf(stderr, "pointact-bench pipeline: %s\n", st.message());
          return 1;
        }
        sensors::DepthHistory depth(4, calib.color.width, calib.color.height);
        const HeadInputs hin = make_head_inputs(d, o.vl_tokens, 7);
        pipeline::VlFeaturesFrame feat;
        pipeline::reserve_vl_frame(o.vl_tokens, d.vl_width, &feat);
        feat.valid = true;
        feat.episode_id = 1;
        feat.sample_id = 1;
        feat.num_tokens = o.vl_tokens;
        feat.width = d.vl_width;
        std::memcpy(feat.data.data(), hin.vl.data(), hin.vl.size() * sizeof(float));
        std::memcpy(feat.image_mask, hin.image_mask.data(), hin.image_mask.size());
        std::memcpy(feat.attention_mask, hin.attention_mask.data(), hin.attention_mask.size());
        auto state = std::make_unique<pipeline::RobotState>();
        state->tcp_position_m[0] = 0.4;
        state->tcp_position_m[2] = 0.3;
        state->finger_width_m[0] = state->finger_width_m[1] = 0.04;
        auto instr = std::make_unique<pipeline::Instruction>();
        instr->episode_id = 1;
        auto g = std::make_unique<pipeline::Grounding>();
        g->episode_id = 1;
        g->image_width = static_cast<std::uint32_t>(calib.color.width);
        g->image_height = static_cast<std::uint32_t>(calib.color.height);
        g->coord_mode = static_cast<std::uint8_t>(pipeline::CoordMode::kPixels);
        g->num_points = 2;
        g->points[0].u = 300;
        g->points[0].v = 250;
        g->points[0].role = static_cast<std::uint8_t>(pipeline::PointRole::kTarget);
        g->points[1].u = 420;
        g->points[1].v = 300;
        g->points[1].role = static_cast<std::uint8_t>(pipeline::PointRole::kPlacement);
        auto rep = std::make_unique<pipeline::TickReport>();
        std::vector<double> total, checks, grounding, head_us, output;
        for (int i = 0; i < o.warmup + o.ticks; ++i) {
          const std::int64_t now = core::now_ns();
          // A new depth frame every tick, as the camera delivers them: the grounding below quotes it, so its
          // age stays that of one tick (with a single frame, a slow head aged it past the grounding limit:
          // 60 s after 85 ticks of 0.7 s).
          std::memcpy(depth.begin_write(), depth_mm.data(), depth_mm.size() * sizeof(std::uint16_t));
          depth.end_write(now);
          state->stamp_ns = now;
          feat.stamp_ns = now;
          feat.sample_id = static_cast<std::uint64_t>(i) + 1;  // a new VL sample every tick: cold K/V (worst case)
          g->source_stamp_ns = depth.newest_stamp_ns();
          pipeline::TickInputs in;
          in.state = state.get();
          in.instruction = instr.get();
          in.new_grounding = g.get();  // a fresh grounding every tick: the lift runs on each one
          in.features = &feat;
          in.depth = &depth;
          if (!pipe->tick(in, rep.get())) {
            std::fprintf(stderr, "pointact-bench pipeline: tick %d did not move: %s\n", i, rep->detail);
            return 1;
          }
          if (i < o.warmup) continue;
          total.push_back(ns_to_us(rep->timing.total_ns));
          checks.push_back(ns_to_us(rep->timing.checks_ns));
          grounding.push_back(ns_to_us(rep->timing.grounding_ns));
          head_us.push_back(ns_to_us(rep->timing.head_ns));
          output.push_back(ns_to_us(rep->timing.output_ns));
        }
        const Summary st = summarize(total), sc = summarize(checks), sg = summarize(grounding), sh = summarize(head_us),
                      so = summarize(output);
        std::fprintf(
            stderr,
            "pipeline: H %d, %s, %d thread(s): tick p50 %.0f µs (checks %.1f, grounding %.1f, head %.0f, output "
            "%.1f); spatial path p50 %.1f µs (lift %.1f + MLP %.1f; checksum %.3g)\n",
            d.horizon, prec.c_str(), threads, st.p50, sc.p50, sg.p50, sh.p50, so.p50, sp.p50, sl.p50, sm.p50, checksum);
        w.begin_object();
        w.str("checkpoint", ck).integer("horizon", d.horizon).integer("vl_tokens", o.vl_tokens);
        w.str("precision", prec).integer("threads", threads).str("normalization", norm_source);
        w.str("units", "microseconds").str("grounding", "a new grounding lifted every tick (worst case)");
        write_summary(&w, "tick_us", st);
        write_summary(&w, "checks_us", sc);
        write_summary(&w, "grounding_us", sg);
        write_summary(&w, "head_us", sh);
        write_summary(&w, "output_us", so);
        write_summary(&w, "spatial_path_us", sp);
        write_summary(&w, "spatial_lift_us", sl);
        write_summary(&w, "spatial_mlp_us", sm);
        w.end_object();
        char b[320];
        std::snprintf(b, sizeof b, "| H %d | %s | %d | %.0f | %.0f | %.1f | %.1f | %.0f | %.1f | %.1f |\n", d.horizon,
                      prec.c_str(), threads, st.p50, st.p99, sc.p50, sg.p50, sh.p50, so.p50, sp.p50);
        md += b;
      }
    }
  }
  w.end_array();
  w.end_object();
  const std::string json = w.text() + "\n";
  return write_reports("pipeline", o, json, md) ? 0 : 1;
}

}  // namespace pointact::bench
