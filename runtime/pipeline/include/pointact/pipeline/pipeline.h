// One control tick of pointactd (DESIGN.md §1, method.md §2–3): check every input's age and values,
// keep the episode's sub-goal, lift a new grounding through the depth frame of its source image, form
// d = p_active − p_gripper, run the head and unnormalise its chunk into relative-EE actions. Anything
// missing, stale or bad yields no motion and a reason. tick() never blocks and never allocates.
#pragma once

#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "pointact/geometry/calibration_file.h"
#include "pointact/geometry/robust_depth.h"
#include "pointact/kernels/thread_pool.h"
#include "pointact/models/gr00t_head.h"
#include "pointact/msgs/msgs.h"
#include "pointact/pipeline/normalization.h"
#include "pointact/pipeline/subgoal.h"
#include "pointact/pipeline/vl_features.h"
#include "pointact/sensors/depth_history.h"

namespace pointact::pipeline {

struct PipelineConfig {
  std::int64_t state_max_age_ns = 100'000'000;
  std::int64_t features_max_age_ns = 1'000'000'000;
  std::int64_t depth_max_age_ns = 500'000'000;
  std::int64_t grounding_frame_tolerance_ns = 20'000'000;  ///< grounding stamp vs nearest depth frame
  geometry::RobustDepthParams depth;
  SubgoalConfig subgoal;
  int action_dim = 7;            ///< published per step: dx dy dz rx ry rz gripper
  float dt_s = 0.1f;             ///< duration of one chunk step, published for the arm
  bool keep_grounding_on_reject = false;  ///< false: a rejected grounding clears the held targets
  std::uint64_t noise_seed = 1;  ///< the flow's start noise: deterministic per seed and chunk
};

/// The newest inputs the node hands to one tick. Pointers may be null (never received).
struct TickInputs {
  std::int64_t now_ns = 0;
  const msgs::RobotState* state = nullptr;
  const msgs::Instruction* instruction = nullptr;
  const msgs::Grounding* new_grounding = nullptr;  ///< only on the tick it arrived
  const VlFeaturesFrame* features = nullptr;
  const sensors::DepthHistory* depth = nullptr;
};

/// Stage times of one tick in ns (for health and the benchmark's split).
struct TickTiming {
  std::int64_t checks_ns = 0, grounding_ns = 0, head_ns = 0, output_ns = 0, total_ns = 0;
};

struct TickReport {
  std::uint32_t reasons = 0;           ///< Health REASON_* bits
  std::uint32_t blocking = 0;          ///< the subset that prevented motion
  char detail[160] = {};               ///< the first blocking reason in words
  bool motion = false;                 ///< the chunk holds motion
  bool subgoal_switched = false;
  bool grounding_accepted = false;
  TickTiming timing;
};

class Pipeline {
 public:
  /// Takes ownership of the head; checks the model's statistics against the robot state / action layout.
  static std::unique_ptr<Pipeline> create(const PipelineConfig& config, const geometry::Calibration& calibration,
                                          std::unique_ptr<models::Gr00tHead> head, const Normalization& norm,
                                          kernels::ThreadPool* pool, std::string* error);

  /// One tick. Fills *chunk (motion, or hold when nothing may move) and *report. Returns true when
  /// the chunk carries motion.
  bool tick(const TickInputs& in, msgs::ActionChunk* chunk, TickReport* report);

  Subgoal subgoal() const { return subgoal_.active(); }
  std::uint64_t episode_id() const { return subgoal_.episode_id(); }
  bool has_targets() const { return have_targets_; }
  /// Held 3D points in the base frame (valid when has_targets()).
  const double* target_point_m() const { return p_target_m_; }
  const double* placement_point_m() const { return p_placement_m_; }
  std::int64_t grounding_stamp_ns() const { return grounding_stamp_ns_; }
  std::uint64_t rejected_inputs() const { return rejected_; }
  const models::Gr00tHead& head() const { return *head_; }
  const PipelineConfig& config() const { return config_; }

 private:
  Pipeline() = default;
  void block(TickReport* r, std::uint32_t reason, const char* fmt, ...) __attribute__((format(printf, 4, 5)));
  void handle_grounding(const msgs::Grounding& g, const sensors::DepthHistory* depth, TickReport* r);
  bool lift_point(double u, double v, int coord_mode, const msgs::Grounding& g, double* p_base_m,
                  const char* role);

  PipelineConfig config_;
  geometry::Calibration calib_;
  std::unique_ptr<models::Gr00tHead> head_;
  Normalization norm_;
  kernels::ThreadPool* pool_ = nullptr;
  SubgoalTracker subgoal_;
  bool have_episode_ = false;
  bool have_targets_ = false;
  double p_target_m_[3] = {}, p_placement_m_[3] = {};
  std::int64_t grounding_stamp_ns_ = 0;
  std::uint32_t grounding_reject_ = 0;  ///< sticky reason of the last rejected grounding
  char grounding_detail_[160] = {};
  std::uint64_t seq_ = 0, rejected_ = 0;
  std::vector<std::uint16_t> depth_scratch_;
  std::vector<float> state_, noise_, raw_chunk_, displacement_;
  std::string head_error_;
};

}  // namespace pointact::pipeline
