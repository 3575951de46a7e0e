// One control tick of pointactd (DESIGN.md §1, method.md §2–3): check every input's age and values,
// keep the episode's sub-goal, lift a new grounding through the depth frame of its source image, form
// d = p_active − p_gripper, run the head and unnormalise its chunk into relative-EE actions. Anything
// missing, stale or bad yields no motion and a reason. The tick's whole outcome (chunk or hold, whether
// to publish it, reasons, health state, targets) is its report: the node only converts and publishes.
// No DDS here (plain structs, tick_types.h), time from an injected clock; tick() never blocks or allocates.
#pragma once

#include <cstdint>
#include <memory>
#include <vector>

#include "pointact/core/clock.h"
#include "pointact/core/status.h"
#include "pointact/geometry/calibration_file.h"
#include "pointact/geometry/robust_depth.h"
#include "pointact/kernels/thread_pool.h"
#include "pointact/models/gr00t_head.h"
#include "pointact/models/pi05_head.h"
#include "pointact/pipeline/normalization.h"
#include "pointact/pipeline/prefix_kv.h"
#include "pointact/pipeline/subgoal.h"
#include "pointact/pipeline/tick_types.h"
#include "pointact/pipeline/vl_features.h"
#include "pointact/safety/envelope.h"
#include "pointact/sensors/depth_history.h"

namespace pointact::pipeline {

struct PipelineConfig {
  std::int64_t state_max_age_ns = 100'000'000;
  std::int64_t features_max_age_ns = 1'000'000'000;
  std::int64_t depth_max_age_ns = 500'000'000;
  std::int64_t grounding_frame_tolerance_ns = 20'000'000;  ///< grounding stamp vs nearest depth frame
  std::int64_t grounding_max_age_ns = 60'000'000'000;      ///< a held grounding older than this blocks motion
  /// A grounding of an image taken more than this before the episode began is refused: a reused
  /// episode id (or a re-delivered old reply) never brings back an old target.
  std::int64_t grounding_before_episode_ns = 1'000'000'000;
  /// How long a motion chunk may be executed after its observation: 0 = its whole horizon (horizon·dt).
  std::int64_t chunk_validity_ns = 0;
  safety::Envelope envelope;  ///< every motion chunk is checked against it before publishing
  geometry::RobustDepthParams depth;
  SubgoalConfig subgoal;
  int action_dim = 7;                     ///< published per step: dx dy dz rx ry rz gripper
  float dt_s = 0.1f;                      ///< duration of one chunk step, published for the arm
  bool keep_grounding_on_reject = false;  ///< false: a rejected grounding clears the held targets
  bool hold_on_blocked = false;           ///< on_blocked: hold — publish a hold chunk on every blocked tick
  std::uint64_t noise_seed = 1;           ///< the flow's start noise: deterministic per seed and chunk
  /// A model without the spatial MLP is refused unless this is set: such a head ignores d (a baseline to
  /// compare against, as the rig's evaluation runs one), while grounding and sub-goals still gate motion.
  bool allow_no_spatial_mlp = false;
};

/// The newest inputs the node hands to one tick. Pointers may be null (never received).
struct TickInputs {
  const RobotState* state = nullptr;
  const Instruction* instruction = nullptr;
  const Grounding* new_grounding = nullptr;      ///< only on the tick it arrived
  const VlFeaturesFrame* features = nullptr;     ///< GR00T: the backbone's VL tokens
  const PrefixKvFrame* prefix = nullptr;         ///< π0.5: the backbone's per-layer prefix K/V
  const sensors::DepthHistory* depth = nullptr;  ///< null: no camera configured
};

/// Stage times of one tick in ns (for health and the benchmark's split), from the clock's monotonic time.
struct TickTiming {
  std::int64_t checks_ns = 0, grounding_ns = 0, head_ns = 0, output_ns = 0, total_ns = 0;
};

/// Everything one tick decided.
struct TickReport {
  ActionChunk chunk;                  ///< motion, or a hold that carries no stale numbers
  bool publish = false;               ///< the node must publish `chunk` (motion, hold per config, or stop)
  bool motion = false;                ///< the chunk holds motion
  ReasonSet reasons = 0;              ///< every reason seen this tick
  ReasonSet blocking = 0;             ///< the subset that prevented motion
  char detail[kDetailCapacity] = {};  ///< the first blocking reason in words
  HealthState health = HealthState::kOk;
  std::uint64_t episode_id = 0;
  bool episode_started = false;  ///< this tick began a new episode
  Subgoal subgoal = Subgoal::kReachTarget;
  bool subgoal_switched = false;
  bool grounding_received = false;
  bool grounding_accepted = false;
  bool grounding_needed = false;  ///< no usable grounding for this episode (none, rejected or stale): ask the VLM
  bool has_targets = false;
  double target_point_m[3] = {}, placement_point_m[3] = {};  ///< base frame, valid when has_targets
  std::int64_t state_age_ns = -1, features_age_ns = -1, grounding_age_ns = -1, depth_age_ns = -1;  ///< −1: none
  std::uint64_t rejected_inputs = 0;      ///< inputs refused since start
  std::uint64_t envelope_violations = 0;  ///< chunks the safety envelope refused since start
  TickTiming timing;
};

class Pipeline {
 public:
  /// Takes ownership of the head; checks the model's statistics against the robot state / action layout.
  static Status create(const PipelineConfig& config, const geometry::Calibration& calibration,
                       std::unique_ptr<models::Gr00tHead> head, const Normalization& norm, kernels::ThreadPool* pool,
                       const core::Clock& clock, std::unique_ptr<Pipeline>* out);
  /// The same with π0.5's action expert: its input is the backbone's prefix K/V (TickInputs::prefix), not
  /// VL tokens, and the robot state reaches it through the backbone's prompt, not the head.
  static Status create(const PipelineConfig& config, const geometry::Calibration& calibration,
                       std::unique_ptr<models::Pi05Head> head, const Normalization& norm, kernels::ThreadPool* pool,
                       const core::Clock& clock, std::unique_ptr<Pipeline>* out);

  /// One tick at clock.now(). Returns report->motion.
  bool tick(const TickInputs& in, TickReport* report);
  /// The hold to leave as the arm's newest command when pointactd stops (the sequence goes on).
  ActionChunk shutdown_hold();

  /// The GR00T head; only when !is_pi05().
  const models::Gr00tHead& head() const { return *head_; }
  bool is_pi05() const { return pi05_ != nullptr; }
  /// The π0.5 expert; only when is_pi05().
  const models::Pi05Head& pi05_head() const { return *pi05_; }
  /// What the expert's prefix frames must match (π0.5 only).
  PrefixKvShape prefix_shape() const;
  const PipelineConfig& config() const { return config_; }

 private:
  Pipeline() = default;
  void block(TickReport* r, Reason reason, const char* fmt, ...) __attribute__((format(printf, 4, 5)));
  bool check_state(const RobotState* s, std::int64_t now, TickReport* r);
  void check_features(const VlFeaturesFrame* f, std::int64_t now, TickReport* r);
  void check_prefix(const PrefixKvFrame* f, std::int64_t now, TickReport* r);
  void check_backbone_sample(const char* what, std::int64_t stamp_ns, std::uint64_t episode_id, std::int64_t now,
                             TickReport* r);
  static Status init(const PipelineConfig& config, const geometry::Calibration& calibration, const Normalization& norm,
                     int horizon, int action_dim, int spatial_hidden, kernels::ThreadPool* pool,
                     const core::Clock& clock, std::unique_ptr<Pipeline>* out);
  bool run_pi05(const PrefixKvFrame& f, TickReport* r);
  bool finish_chunk(int horizon, int action_dim, TickReport* r);
  void handle_grounding(const Grounding& g, const sensors::DepthHistory* depth);
  void check_output(TickReport* r);
  bool run_head(const RobotState& s, const VlFeaturesFrame& f, TickReport* r);
  void finish(std::int64_t now, std::int64_t t0, const TickInputs& in, TickReport* r);

  PipelineConfig config_;
  geometry::Calibration calib_;
  std::unique_ptr<models::Gr00tHead> head_;
  std::unique_ptr<models::Pi05Head> pi05_;
  Normalization norm_;
  kernels::ThreadPool* pool_ = nullptr;
  core::Clock clock_;
  SubgoalTracker subgoal_;
  bool have_episode_ = false;
  std::int64_t episode_start_ns_ = 0;  ///< clock.now() when the episode's instruction was first seen
  bool have_targets_ = false;
  bool moved_last_tick_ = false;
  double p_target_m_[3] = {}, p_placement_m_[3] = {};
  std::int64_t grounding_stamp_ns_ = 0;
  ReasonSet grounding_reject_ = 0;  ///< sticky reason of the last rejected grounding
  char grounding_detail_[kDetailCapacity] = {};
  std::uint64_t seq_ = 0, rejected_ = 0, envelope_violations_ = 0;
  std::vector<std::uint16_t> depth_scratch_;
  std::vector<float> state_, noise_, raw_chunk_, displacement_;
};

}  // namespace pointact::pipeline
