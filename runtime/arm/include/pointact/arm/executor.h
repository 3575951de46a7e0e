// The arm-side executor: turns pointactd's action chunks into a setpoint stream at the arm's rate. Each
// chunk is time-indexed from its observation stamp (step k is the pose for t_obs + (k + 1)·dt, so steps
// whose time has passed are skipped: latency compensation), consecutive chunks are blended, poses are
// interpolated in SE(3) (positions linearly, rotations by slerp), and the setpoints obey the envelope and
// velocity / acceleration limits. No chunk within the watchdog, a chunk past its validity, a hold, or a
// lost source: decelerate to a hold within max_stop_time_s(). libfranka-style: the driver asks for the
// setpoint at time t. Not thread-safe (one control thread feeds it and reads it); never allocates.
#pragma once

#include <Eigen/Geometry>
#include <array>
#include <cstdint>

#include "pointact/arm/executor_config.h"
#include "pointact/msgs/msgs.h"

namespace pointact::arm {

/// One instant on both clocks: chunk stamps are wall-clock (CLOCK_REALTIME of the producer); everything
/// the executor schedules runs on the monotonic clock, so a wall-clock jump after a chunk arrived does
/// not move its steps.
struct TimePoint {
  std::int64_t wall_ns = 0;
  std::int64_t mono_ns = 0;
};

enum class ExecState : std::uint8_t {
  kNoPose,    ///< no measured pose yet: no setpoint to give
  kHolding,   ///< standing still at the hold pose
  kTracking,  ///< following a motion chunk
  kStopping,  ///< decelerating to a hold
};
const char* exec_state_name(ExecState s);

/// Why the executor stopped tracking, or refused a chunk.
enum class ExecEvent : std::uint8_t {
  kNone,
  kHoldChunk,       ///< pointactd sent a hold
  kWatchdog,        ///< no chunk within watchdog
  kChunkExpired,    ///< the newest chunk's validity ended
  kSourceLost,      ///< the DDS writer's liveliness was lost (pointactd died)
  kStale,           ///< refused: seq not newer than the last accepted one (duplicate or out of order)
  kFromTheFuture,   ///< refused: stamped ahead of our clock by more than max_future
  kAlreadyExpired,  ///< refused: its validity ended before it arrived
  kMalformed,       ///< refused: horizon, action_dim, dt or reference pose unusable
  kEnvelope,        ///< refused: a step leaves the envelope or holds a NaN
  kNoMeasuredPose,  ///< refused: no robot state yet (or only one outside the workspace)
  kReferenceFar,    ///< refused: its reference pose is far from where the arm is commanded (stale or foreign)
  kShutdown,        ///< refused: the executor is shutting down
};
const char* exec_event_name(ExecEvent e);

struct Setpoint {
  std::int64_t wall_ns = 0;
  double p_base_m[3] = {};
  double q_base_xyzw[4] = {0, 0, 0, 1};
  double gripper_width_m = 0;
  ExecState state = ExecState::kNoPose;
  std::uint64_t chunk_seq = 0;  ///< the chunk being followed (0: none)
  bool limited = false;         ///< the velocity or acceleration limit shaped this setpoint
};

struct ExecutorStats {
  std::uint64_t chunks_received = 0, motion_accepted = 0, holds_accepted = 0, refused = 0;
  std::array<std::uint64_t, 16> refused_by{};  ///< indexed by ExecEvent
  std::uint64_t stops = 0;
  std::array<std::uint64_t, 16> stops_by{};
  std::uint64_t setpoints = 0, limited_setpoints = 0;
};

class Executor {
 public:
  static Status create(const ExecutorConfig& config, Executor* out);

  /// The arm's measured pose (from its robot state). The first finite one inside the workspace becomes
  /// the hold pose; false while none has been (an arm outside the box gets no setpoint at all).
  bool set_measured(const double* p_base_m, const double* rotvec_rad, double gripper_width_m);
  /// A chunk arrived at `at`. Returns kNone when accepted, else why it was refused (it then changes nothing).
  ExecEvent on_chunk(const msgs::ActionChunk& chunk, TimePoint at, char* detail = nullptr, std::size_t cap = 0);
  /// The chunk writer is gone (DDS liveliness lost): stop now rather than at the watchdog.
  void on_source_lost(TimePoint at);
  /// Stop and refuse every later chunk (the process is exiting): the arm comes to a hold and stays.
  void shutdown();
  /// The setpoint for time `at` (at.mono_ns non-decreasing). False while no pose is known.
  bool next(TimePoint at, Setpoint* out);

  ExecState state() const { return state_; }
  ExecEvent last_stop() const { return last_stop_; }
  const ExecutorStats& stats() const { return stats_; }
  const ExecutorConfig& config() const { return cfg_; }

  /// A chunk resampled as knots on the monotonic clock (public for tests and the benchmark).
  struct Plan {
    static constexpr int kMaxKnots = 1 + static_cast<int>(msgs::kChunkActionsCapacity / 7);
    int knots = 0;                ///< knot 0 is the reference pose at t_obs
    std::int64_t t0_mono_ns = 0;  ///< t_obs on the monotonic clock
    std::int64_t dt_ns = 0;       ///< knot spacing
    std::int64_t valid_until_mono_ns = 0;
    std::uint64_t seq = 0;
    std::array<Eigen::Vector3d, kMaxKnots> p;
    std::array<Eigen::Quaterniond, kMaxKnots> q;
    std::array<double, kMaxKnots> gripper_m{};
  };

 private:
  struct Desired {
    Eigen::Vector3d p = Eigen::Vector3d::Zero();
    Eigen::Quaterniond q = Eigen::Quaterniond::Identity();
    double gripper_m = 0;
  };
  static Desired sample(const Plan& plan, std::int64_t t_mono_ns);
  Desired desired_at(std::int64_t t_mono_ns) const;
  void stop(ExecEvent why);
  void track(const Desired& d, double dt_s, Setpoint* out);
  void decelerate(double dt_s);
  ExecEvent refuse(ExecEvent why);

  ExecutorConfig cfg_;
  ExecState state_ = ExecState::kNoPose;
  ExecEvent last_stop_ = ExecEvent::kNone;
  ExecutorStats stats_;
  // Commanded pose and its velocities (base frame; angular velocity spatial).
  Eigen::Vector3d p_cmd_ = Eigen::Vector3d::Zero(), v_cmd_ = Eigen::Vector3d::Zero();
  Eigen::Quaterniond q_cmd_ = Eigen::Quaterniond::Identity();
  Eigen::Vector3d w_cmd_ = Eigen::Vector3d::Zero();
  // The last setpoint that passed the guard (finite, inside the box): what a failing one is replaced by.
  Eigen::Vector3d last_good_p_ = Eigen::Vector3d::Zero();
  Eigen::Quaterniond last_good_q_ = Eigen::Quaterniond::Identity();
  double last_good_gripper_m_ = 0;
  bool shut_down_ = false;
  double gripper_cmd_m_ = 0, gripper_target_m_ = 0;
  Desired last_desired_;
  bool have_last_desired_ = false;
  std::array<Plan, 2> plans_;  ///< the one followed and the one fading out
  int current_ = 0;
  bool fading_ = false;  ///< plans_[1 − current_] still fades out
  bool fade_from_hold_ = false;
  Desired fade_hold_;  ///< when fading in from a hold: the pose held
  std::int64_t fade_start_mono_ns_ = 0;
  std::int64_t last_chunk_mono_ns_ = 0, last_mono_ns_ = 0;
  std::uint64_t last_seq_ = 0;
  bool seq_reset_ = true;  ///< after a stop for a lost source, any seq starts a new stream
};

}  // namespace pointact::arm
