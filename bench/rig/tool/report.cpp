#include <algorithm>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "demo_types.h"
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
      if (c.z() > 0.05)
        ee_path.emplace_back(static_cast<int>(std::lround(s.color.fx * c.x() / c.z() + s.color.ppx)),
                             static_cast<int>(std::lround(s.color.fy * c.y() / c.z() + s.color.ppy)));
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
std::string vec(const Eigen::Vector3d& v) {
  char b[96];
  std::snprintf(b, sizeof b, "[%.4f, %.4f, %.4f]", v.x(), v.y(), v.z());
  return b;
}
std::string quote(const std::string& s) {
  std::string o = "\"";
  for (char c : s) o += (c == '"' || c == '\\') ? std::string("\\") + c : std::string(1, c);
  return o + "\"";
}
}  // namespace

bool write_report_json(const std::string& path, const std::vector<EpisodeResult>& eps, const std::string& machine,
                       const std::string& renderer, bool random_weights, std::string* error) {
  std::ofstream o(path);
  if (!o) {
    *error = path + ": cannot create";
    return false;
  }
  o << "{\n  \"machine\": " << quote(machine) << ",\n  \"renderer\": " << quote(renderer) << ",\n  \"head_weights\": "
    << quote(random_weights ? "random (no trained demo policy): no task success is claimed" : "trained")
    << ",\n  \"episodes\": [\n";
  for (std::size_t i = 0; i < eps.size(); ++i) {
    const EpisodeResult& e = eps[i];
    char b[2048];
    std::snprintf(
        b, sizeof b,
        "    {\"name\": %s, \"instruction\": %s, \"episode_id\": %llu, \"arm_mode\": %s, \"grounded\": %s,\n"
        "     \"target_px\": [%.1f, %.1f], \"placement_px\": [%.1f, %.1f],\n"
        "     \"target_m\": %s, \"target_truth_m\": %s, \"target_error_mm\": %.2f,\n"
        "     \"placement_m\": %s, \"placement_truth_m\": %s, \"placement_error_mm\": %.2f,\n"
        "     \"subgoal_switch_s\": %.3f, \"chunks\": %d, \"motion_chunks\": %d, \"seq_increasing\": %s,\n"
        "     \"head_latency_us\": {\"p50\": %.0f, \"p99\": %.0f}, \"chunk_age_ms\": {\"p50\": %.2f, \"p99\": %.2f},\n"
        "     \"tick_latency_us\": {\"p50\": %u, \"p99\": %u},\n"
        "     \"malformed_replies\": %d, \"motion_while_malformed\": %d, \"malformed_reason_on_health\": %s,\n"
        "     \"final_tcp_m\": %s, \"final_object_m\": %s, \"object_to_placement_mm\": %.1f, \"duration_s\": %.2f}%s\n",
        quote(e.spec.name).c_str(), quote(e.spec.instruction).c_str(), static_cast<unsigned long long>(e.episode_id),
        quote(e.spec.mode == ArmMode::kServoToTarget ? "servo_to_target" : "execute_chunks").c_str(),
        e.grounded ? "true" : "false", e.target_px.u, e.target_px.v, e.placement_px.u, e.placement_px.v,
        vec(e.target_m).c_str(), vec(e.truth_target_m).c_str(),
        e.have_target ? 1e3 * (e.target_m - e.truth_target_m).norm() : -1.0, vec(e.placement_m).c_str(),
        vec(e.truth_placement_m).c_str(), e.have_placement ? 1e3 * (e.placement_m - e.truth_placement_m).norm() : -1.0,
        e.switch_time_s, e.chunks, e.motion_chunks, e.seq_increasing ? "true" : "false", percentile(e.inference_us, 50),
        percentile(e.inference_us, 99), percentile(e.chunk_age_ms, 50), percentile(e.chunk_age_ms, 99), e.tick_p50_us,
        e.tick_p99_us, e.malformed_sent, e.motion_while_malformed, e.malformed_reason_seen ? "true" : "false",
        vec(e.final_tcp_m).c_str(), vec(e.final_object_m).c_str(), e.object_to_placement_mm, e.duration_s,
        i + 1 < eps.size() ? "," : "");
    o << b;
  }
  o << "  ]\n}\n";
  if (!o.good()) {
    *error = path + ": write failed";
    return false;
  }
  return true;
}

}  // namespace pointact::rig
