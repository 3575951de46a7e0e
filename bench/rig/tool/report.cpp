#include <algorithm>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "demo_types.h"
#include "pointact/core/json_writer.h"
#include "pointact/core/percentile.h"

namespace pointact::rig {

double percentile(std::vector<double> v, double p) { return core::percentile_in_place(v.data(), v.size(), p); }

bool write_contact_sheet(const std::string& path, const std::vector<EpisodeResult>& eps, std::string* error) {
  std::vector<cv::Mat> tiles;
  for (const EpisodeResult& e : eps) {
    const RgbdFrame& f = e.snapshot;
    cv::Mat tile(480, 640, CV_8UC3, cv::Scalar(30, 30, 30));
    if (f.width == 640 && f.height == 480) {
      cv::Mat rgb(f.height, f.width, CV_8UC3, const_cast<std::uint8_t*>(f.rgb.data()));
      cv::cvtColor(rgb, tile, cv::COLOR_RGB2BGR);
    }
    // The gripper's path, projected with the true camera.
    const Scene& s = e.scene_at_grounding;
    std::vector<cv::Point> ee_path;
    for (const Eigen::Vector3d& p : e.tcp_path) {
      const Eigen::Vector3d c = s.T_base_cam.inverse() * p;
      if (c.z() > 0.05) {
        ee_path.emplace_back(static_cast<int>(std::lround(s.color.fx * c.x() / c.z() + s.color.ppx)),
                             static_cast<int>(std::lround(s.color.fy * c.y() / c.z() + s.color.ppy)));
      }
    }
    if (ee_path.size() > 1) cv::polylines(tile, ee_path, false, cv::Scalar(0, 220, 255), 2, cv::LINE_AA);
    if (e.grounded) {
      cv::circle(tile, cv::Point(static_cast<int>(e.target_px.u), static_cast<int>(e.target_px.v)), 7,
                 cv::Scalar(0, 0, 255), 2, cv::LINE_AA);
      cv::circle(tile, cv::Point(static_cast<int>(e.placement_px.u), static_cast<int>(e.placement_px.v)), 7,
                 cv::Scalar(255, 120, 0), 2, cv::LINE_AA);
    }
    cv::putText(tile, e.spec.name, cv::Point(8, 20), cv::FONT_HERSHEY_SIMPLEX, 0.5, cv::Scalar(255, 255, 255), 1,
                cv::LINE_AA);
    cv::putText(tile, "\"" + e.spec.instruction + "\"", cv::Point(8, 42), cv::FONT_HERSHEY_SIMPLEX, 0.5,
                cv::Scalar(255, 255, 255), 1, cv::LINE_AA);
    cv::putText(tile, "red: target  blue: placement  yellow: gripper path", cv::Point(8, 470), cv::FONT_HERSHEY_SIMPLEX,
                0.45, cv::Scalar(230, 230, 230), 1, cv::LINE_AA);
    tiles.push_back(tile);
  }
  if (tiles.empty()) {
    *error = "no episodes";
    return false;
  }
  while (tiles.size() % 2 != 0) tiles.push_back(cv::Mat(480, 640, CV_8UC3, cv::Scalar(30, 30, 30)));
  std::vector<cv::Mat> rows;
  for (std::size_t i = 0; i < tiles.size(); i += 2) {
    cv::Mat row;
    cv::hconcat(tiles[i], tiles[i + 1], row);
    rows.push_back(row);
  }
  cv::Mat sheet;
  cv::vconcat(rows, sheet);
  if (!cv::imwrite(path, sheet)) {
    *error = path + ": cannot write PNG";
    return false;
  }
  return true;
}

namespace {
void vec(core::JsonWriter* w, const char* key, const Eigen::Vector3d& v) {
  w->begin_array(key).num(nullptr, v.x()).num(nullptr, v.y()).num(nullptr, v.z()).end_array();
}
void p50_p99(core::JsonWriter* w, const char* key, const std::vector<double>& v) {
  w->begin_object(key).num("p50", percentile(v, 50)).num("p99", percentile(v, 99)).end_object();
}
}  // namespace

bool write_report_json(const std::string& path, const std::vector<EpisodeResult>& eps, const std::string& machine,
                       const std::string& renderer, const std::string& model, bool servo, std::string* error) {
  core::JsonWriter w;
  w.begin_object();
  w.str("machine", machine).str("renderer", renderer);
  w.str("model", model).str("grasp_episodes", servo ? "scripted servo (--servo)" : "the policy's chunks");
  w.begin_array("episodes");
  for (const EpisodeResult& e : eps) {
    w.begin_object();
    w.str("name", e.spec.name)
        .str("instruction", e.spec.instruction)
        .integer("episode_id", static_cast<long long>(e.episode_id));
    w.str("arm_mode", e.spec.mode == ArmMode::kServoToTarget ? "servo_to_target" : "executor_setpoints");
    w.boolean("grounded", e.grounded);
    w.begin_array("target_px").num(nullptr, e.target_px.u).num(nullptr, e.target_px.v).end_array();
    w.begin_array("placement_px").num(nullptr, e.placement_px.u).num(nullptr, e.placement_px.v).end_array();
    vec(&w, "target_m", e.target_m);
    vec(&w, "target_truth_m", e.truth_target_m);
    w.num("target_error_mm", e.have_target ? 1e3 * (e.target_m - e.truth_target_m).norm() : -1.0);
    vec(&w, "placement_m", e.placement_m);
    vec(&w, "placement_truth_m", e.truth_placement_m);
    w.num("placement_error_mm", e.have_placement ? 1e3 * (e.placement_m - e.truth_placement_m).norm() : -1.0);
    w.num("subgoal_switch_s", e.switch_time_s).integer("chunks", e.chunks).integer("motion_chunks", e.motion_chunks);
    w.boolean("seq_increasing", e.seq_increasing);
    p50_p99(&w, "head_latency_us", e.inference_us);
    p50_p99(&w, "chunk_age_ms", e.chunk_age_ms);
    p50_p99(&w, "grounding_latency_ms", e.grounding_latency_ms);
    w.integer("groundings", static_cast<long long>(e.grounding_latency_ms.size()));
    w.begin_object("tick_latency_us").integer("p50", e.tick_p50_us).integer("p99", e.tick_p99_us).end_object();
    w.integer("malformed_replies", e.malformed_sent).integer("motion_while_malformed", e.motion_while_malformed);
    w.boolean("malformed_reason_on_health", e.malformed_reason_seen);
    vec(&w, "final_tcp_m", e.final_tcp_m);
    vec(&w, "final_object_m", e.final_object_m);
    w.num("object_to_placement_mm", e.object_to_placement_mm).num("duration_s", e.duration_s);
    w.boolean("placed", e.placed);
    if (e.arm.ran) {
      const ArmFigures& a = e.arm;
      auto accel = [&w](const char* key, const BoundaryAccel& b) {
        w.begin_object(key)
            .num("peak_mps2", b.peak_mps2)
            .num("mean_peak_mps2", b.mean_peak_mps2)
            .integer("boundaries", b.boundaries)
            .integer("limited_setpoints", static_cast<long long>(b.limited))
            .end_object();
      };
      w.begin_object("executor");
      w.num("rate_hz", rig_executor_config().rate_hz);
      w.begin_object("period_us")
          .num("p50", a.period_p50_us)
          .num("p99", a.period_p99_us)
          .num("max", a.period_max_us)
          .integer("count", static_cast<long long>(a.periods))
          .end_object();
      w.begin_object("chunk_to_first_setpoint_us")
          .num("p50", a.chunk_to_setpoint_p50_us)
          .num("p99", a.chunk_to_setpoint_p99_us)
          .end_object();
      w.integer("chunks_followed", static_cast<long long>(a.accepted))
          .integer("chunks_refused", static_cast<long long>(a.refused))
          .integer("stops", static_cast<long long>(a.stops))
          .integer("limited_setpoints", static_cast<long long>(a.limited));
      if (a.killed_mono_ns > 0) {
        w.begin_object("pointactd_sigkill")
            .num("at_s", a.killed_at_s)
            .num("to_hold_ms", a.kill_to_hold_ms)
            .boolean("held_before_kill", a.held_before_kill)
            .str("stopped_by", a.stop_cause)
            .end_object();
      }
      w.begin_object("boundary_acceleration");
      accel("crossfade", a.crossfade);
      accel("no_blend", a.no_blend);
      accel("crossfade_limits_lifted", a.crossfade_unlimited);
      accel("no_blend_limits_lifted", a.no_blend_unlimited);
      w.end_object();
      w.end_object();
    }
    w.end_object();
  }
  w.end_array();
  w.end_object();
  std::ofstream o(path);
  o << w.text() << "\n";
  if (!o.good()) {
    *error = path + ": cannot write";
    return false;
  }
  return true;
}

}  // namespace pointact::rig
