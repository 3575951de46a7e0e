// pointactd's configuration file (YAML; every key documented in firmware/pointactd/pointactd.yaml,
// unknown keys are errors). Relative paths are resolved against the config file's folder.
#pragma once

#include <string>

#include "pointact/core/realtime.h"
#include "pointact/core/status.h"
#include "pointact/dds/participant.h"
#include "pointact/dds_camera/dds_camera_source.h"
#include "pointact/pipeline/pipeline.h"
#include "pointact/sensors/sensor_source.h"

namespace pointact::node {

struct NodeConfig {
  std::string model_path;
  std::string precision = "int8";  ///< int8 | fp32
  int threads = 2;                 ///< kernel threads, counting the control thread
  int max_vl_tokens = 256;
  int max_prefix_tokens = 816;  ///< π0.5: prefix rows of the backbone's KV cache (3 images of 256 + prompt)
  std::string calibration_path;
  dds::DdsSettings dds;
  /// DDS deadline offered on action_chunk (a chunk at least this often) and the writer's automatic
  /// liveliness lease (the arm learns within it that pointactd is gone). Readers request at least these.
  std::int64_t chunk_deadline_ns = 250'000'000;
  std::int64_t liveliness_lease_ns = 250'000'000;
  std::string control_mode = "fixed_rate";  ///< fixed_rate | back_to_back | lockstep (simulation)
  double rate_hz = 10.0;
  pipeline::PipelineConfig pipeline;
  int depth_history_frames = 30;
  std::string sensor_source = "replay";  ///< replay | dds_camera | none
  sensors::ReplaySettings replay;
  dds_camera::DdsCameraSettings dds_camera;
  double vlm_image_rate_hz = 2.0;  ///< 0 disables VLM images
  int jpeg_quality = 85;
  double health_rate_hz = 5.0;
  bool log_ticks = false;
  core::RealtimeSettings realtime;
};

/// Reads and validates `path`. "" on success, else "file:line: field 'a.b': ..." .
Status load_node_config(const std::string& path, NodeConfig* out);
/// The same from text (named `file` in messages; relative paths against `base_dir`).
Status parse_node_config(const std::string& text, const std::string& file, const std::string& base_dir,
                         NodeConfig* out);

}  // namespace pointact::node
