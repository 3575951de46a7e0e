#include "pointact/node/node_config.h"

#include <algorithm>
#include <cstdlib>

#include "pointact/config/yaml_reader.h"
#include "pointact/core/file_io.h"
#include "pointact/dds/dds_config.h"
#include "pointact/safety/envelope_config.h"

namespace pointact::node {

namespace {

std::string resolve(const std::string& base, const std::string& p) {
  if (p.empty() || p[0] == '/' || base.empty()) return p;
  return base + "/" + p;
}

}  // namespace

Status parse_node_config(const std::string& text, const std::string& file, const std::string& base, NodeConfig* c) {
  using config::MapReader;
  try {
    MapReader root(config::parse_yaml(text, file), "", file);
    {
      MapReader m = root.map("model");
      c->model_path = resolve(base, m.string("path"));
      if (m.has("precision")) c->precision = m.choice("precision", {"int8", "fp32"});
      if (m.has("threads")) c->threads = m.integer("threads", 1, 64);
      if (m.has("max_vl_tokens")) c->max_vl_tokens = m.integer("max_vl_tokens", 1, 256);
      if (m.has("allow_no_spatial_mlp")) c->pipeline.allow_no_spatial_mlp = m.boolean("allow_no_spatial_mlp");
      if (m.has("max_prefix_tokens")) c->max_prefix_tokens = m.integer("max_prefix_tokens", 1, 1024);
      if (m.has("noise_seed"))
        c->pipeline.noise_seed = static_cast<std::uint64_t>(m.integer("noise_seed", 0, 2147483647));
      m.finish();
    }
    c->calibration_path = resolve(base, root.string("calibration"));
    if (root.has("dds")) {
      MapReader m = root.map("dds");
      dds::read_dds_section(m, base, &c->dds);
      if (m.has("chunk_deadline_ms")) c->chunk_deadline_ns = m.duration_ms("chunk_deadline_ms", 1, 60'000);
      if (m.has("liveliness_lease_ms")) c->liveliness_lease_ns = m.duration_ms("liveliness_lease_ms", 1, 60'000);
      m.finish();
    }
    if (root.has("control")) {
      MapReader m = root.map("control");
      if (m.has("mode")) c->control_mode = m.choice("mode", {"fixed_rate", "back_to_back", "lockstep"});
      // Lockstep hands the clock and the tick to whoever publishes sim_tick: a simulator, never a robot.
      if (c->control_mode == "lockstep" && (c->dds.security.enabled() || c->dds.profile != "loopback")) {
        m.fail("mode",
               "lockstep (simulation: ticks and time from rt/pointact/sim_tick) runs only on dds.profile loopback "
               "without dds.security");
      }
      if (m.has("rate_hz")) c->rate_hz = m.in_range("rate_hz", 0.1, 200);
      if (m.has("on_blocked")) c->pipeline.hold_on_blocked = m.choice("on_blocked", {"no_chunk", "hold"}) == "hold";
      if (m.has("dt_s")) c->pipeline.dt_s = static_cast<float>(m.in_range("dt_s", 0.001, 10));
      if (m.has("action_dim")) c->pipeline.action_dim = m.integer("action_dim", 7, 32);
      if (m.has("log_ticks")) c->log_ticks = m.boolean("log_ticks");
      // In lockstep every tick answers (the simulator waits for it): blocked ticks publish a hold.
      if (c->control_mode == "lockstep") c->pipeline.hold_on_blocked = true;
      m.finish();
    }
    if (root.has("limits")) {
      MapReader m = root.map("limits");
      if (m.has("state_max_age_ms")) c->pipeline.state_max_age_ns = m.duration_ms("state_max_age_ms", 1, 10'000);
      if (m.has("features_max_age_ms"))
        c->pipeline.features_max_age_ns = m.duration_ms("features_max_age_ms", 1, 60'000);
      if (m.has("depth_max_age_ms")) c->pipeline.depth_max_age_ns = m.duration_ms("depth_max_age_ms", 1, 60'000);
      if (m.has("grounding_frame_tolerance_ms")) {
        c->pipeline.grounding_frame_tolerance_ns = m.duration_ms("grounding_frame_tolerance_ms", 0, 10'000);
      }
      if (m.has("grounding_max_age_ms"))
        c->pipeline.grounding_max_age_ns = m.duration_ms("grounding_max_age_ms", 1, 86'400'000);
      if (m.has("grounding_before_episode_ms")) {
        c->pipeline.grounding_before_episode_ns = m.duration_ms("grounding_before_episode_ms", 0, 3'600'000);
      }
      if (m.has("keep_grounding_on_reject"))
        c->pipeline.keep_grounding_on_reject = m.boolean("keep_grounding_on_reject");
      m.finish();
    }
    if (root.has("safety")) {
      MapReader m = root.map("safety");
      safety::read_envelope(m, &c->pipeline.envelope);
      if (m.has("chunk_validity_ms")) c->pipeline.chunk_validity_ns = m.duration_ms("chunk_validity_ms", 0, 60'000);
      m.finish();
    }
    if (root.has("subgoal")) {
      MapReader m = root.map("subgoal");
      if (m.has("closed_width_m")) c->pipeline.subgoal.closed_width_m = m.positive("closed_width_m");
      if (m.has("empty_width_m")) c->pipeline.subgoal.empty_width_m = m.non_negative("empty_width_m");
      if (m.has("rise_m")) c->pipeline.subgoal.rise_m = m.positive("rise_m");
      if (c->pipeline.subgoal.empty_width_m >= c->pipeline.subgoal.closed_width_m) {
        m.fail("empty_width_m", "must be below closed_width_m");
      }
      m.finish();
    }
    if (root.has("depth")) {
      MapReader m = root.map("depth");
      auto& d = c->pipeline.depth;
      if (m.has("window_px")) d.window_px = m.integer("window_px", 1, 31);
      if (d.window_px % 2 == 0) m.fail("window_px", "must be odd");
      if (m.has("min_valid_fraction")) d.min_valid_fraction = m.non_negative("min_valid_fraction");
      if (d.min_valid_fraction > 1) m.fail("min_valid_fraction", "must be in [0, 1]");
      if (m.has("mad_k")) d.mad_k = m.number("mad_k");
      if (m.has("min_depth_m")) d.min_depth_m = m.positive("min_depth_m");
      if (m.has("max_depth_m")) d.max_depth_m = m.positive("max_depth_m");
      if (d.max_depth_m <= d.min_depth_m) m.fail("max_depth_m", "must exceed min_depth_m");
      if (m.has("clip_window_at_border")) d.clip_window_at_border = m.boolean("clip_window_at_border");
      if (m.has("history_frames")) c->depth_history_frames = m.integer("history_frames", 2, 300);
      m.finish();
    }
    if (root.has("sensor")) {
      MapReader m = root.map("sensor");
      c->sensor_source = m.choice("source", {"replay", "dds_camera", "none"});
      if (m.has("replay")) {
        MapReader r = m.map("replay");
        c->replay.folder = resolve(base, r.string("folder"));
        if (r.has("loop")) c->replay.loop = r.boolean("loop");
        if (r.has("rate_scale")) c->replay.rate_scale = r.positive("rate_scale");
        r.finish();
      } else if (c->sensor_source == "replay") {
        m.fail("replay", "sensor.source is replay but sensor.replay.folder is not given");
      }
      if (m.has("dds_camera")) {
        MapReader r = m.map("dds_camera");
        if (r.has("depth_topic")) c->dds_camera.depth_topic = r.string("depth_topic");
        if (r.has("color_topic")) c->dds_camera.color_topic = r.string("color_topic");
        if (r.has("info_topic")) c->dds_camera.info_topic = r.string("info_topic");
        if (r.has("camera_info_mismatch")) {
          c->dds_camera.block_on_info_mismatch = r.choice("camera_info_mismatch", {"block", "warn"}) == "block";
        }
        r.finish();
      }
      m.finish();
    } else {
      c->sensor_source = "none";
    }
    if (root.has("vlm_image")) {
      MapReader m = root.map("vlm_image");
      if (m.has("rate_hz")) c->vlm_image_rate_hz = m.in_range("rate_hz", 0, 100);
      if (m.has("jpeg_quality")) c->jpeg_quality = m.integer("jpeg_quality", 1, 100);
      m.finish();
    }
    if (root.has("health")) {
      MapReader m = root.map("health");
      if (m.has("rate_hz")) c->health_rate_hz = m.in_range("rate_hz", 0.1, 100);
      m.finish();
    }
    if (root.has("realtime")) {
      MapReader m = root.map("realtime");
      if (m.has("sched_fifo_priority")) c->realtime.sched_fifo_priority = m.integer("sched_fifo_priority", 0, 99);
      if (m.has("lock_memory")) c->realtime.lock_memory = m.boolean("lock_memory");
      if (m.has("cpus")) {  // "2,3": a string, since the reader has no integer lists
        const std::string list = m.string("cpus");
        std::size_t pos = 0;
        while (!list.empty() && pos <= list.size()) {
          const std::size_t comma = std::min(list.find(',', pos), list.size());
          const std::string item = list.substr(pos, comma - pos);
          char* end = nullptr;
          const long cpu = std::strtol(item.c_str(), &end, 10);
          if (item.empty() || *end != '\0' || cpu < 0 || cpu > 1023) {
            m.fail("cpus", "expected comma-separated CPU numbers like \"2,3\", found '" + list + "'");
          }
          c->realtime.cpus.push_back(static_cast<int>(cpu));
          pos = comma + 1;
        }
      }
      m.finish();
    }
    root.finish();
    if (static_cast<double>(c->chunk_deadline_ns) < 1e9 / c->rate_hz) {
      throw config::YamlError(file +
                              ": field 'dds.chunk_deadline_ms': shorter than one control period (1/control.rate_hz " +
                              "): every chunk would miss its deadline");
    }
  } catch (const config::YamlError& e) {
    return Status::error(StatusCode::kFormat, "%s", e.what());
  }
  return Status::ok();
}

Status load_node_config(const std::string& path, NodeConfig* out) {
  std::string text;
  POINTACT_RETURN_IF_ERROR(core::read_file(path, &text));
  const auto slash = path.rfind('/');
  return parse_node_config(text, path, slash == std::string::npos ? "." : path.substr(0, slash), out);
}

}  // namespace pointact::node
