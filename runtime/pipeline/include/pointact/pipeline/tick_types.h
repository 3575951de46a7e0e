// The control tick's inputs and outputs as plain C++ structs (no DDS types): the node converts its DDS
// samples into these at its boundary (runtime/node/src/msg_convert.cpp), so the pipeline, its tests and
// the benchmarks never see a generated type. Wire values (roles, coordinate modes) stay raw integers
// where the pipeline must validate what a peer sent.
#pragma once

#include <cstddef>
#include <cstdint>

#include "pointact/pipeline/subgoal.h"

namespace pointact::pipeline {

/// Capacities of the DDS contract (DESIGN.md §4); runtime/node checks them against the IDL at compile time.
inline constexpr int kMaxVlTokens = 256;
inline constexpr int kMaxChunkValues = 1024;  ///< horizon × action_dim
inline constexpr std::size_t kMaxReplyBytes = 4096;
inline constexpr std::size_t kDetailCapacity = 160;

/// Why a tick did not move, or moved degraded: one bit each (Health.reasons on the wire, same values).
enum class Reason : std::uint32_t {
  kStateMissing = 1u << 0,
  kStateStale = 1u << 1,
  kStateInvalid = 1u << 2,
  kFeaturesMissing = 1u << 3,
  kFeaturesStale = 1u << 4,
  kFeaturesInvalid = 1u << 5,
  kInstructionMissing = 1u << 6,
  kGroundingMissing = 1u << 7,
  kGroundingOtherEpisode = 1u << 8,
  kGroundingMalformed = 1u << 9,
  kGroundingOutsideImage = 1u << 10,
  kGroundingNoDepth = 1u << 11,
  kGroundingNoFrame = 1u << 12,
  kDepthStale = 1u << 13,
  kRobotFault = 1u << 14,
  kHeadFailed = 1u << 15,
  kOverrun = 1u << 16,
  kFeaturesOtherEpisode = 1u << 17,
  kGroundingStale = 1u << 18,    ///< the held grounding's image is older than limits.grounding_max_age_ms
  kOutsideWorkspace = 1u << 19,  ///< a chunk step's absolute target leaves the workspace box
  kStepLimit = 1u << 20,         ///< a step moves or turns more than the per-step / per-second limits
  kGripperRange = 1u << 21,      ///< a gripper command outside the configured range
  kOutputInvalid = 1u << 22,     ///< a number to be published is not finite
};
inline constexpr int kNumReasons = 23;

/// A set of reasons (bitwise or of Reason values).
using ReasonSet = std::uint32_t;
constexpr ReasonSet bit(Reason r) { return static_cast<ReasonSet>(r); }
constexpr bool has(ReasonSet set, Reason r) { return (set & bit(r)) != 0; }
/// The stable log name of reason bit `index` (0 … kNumReasons − 1), "unknown" outside.
const char* reason_name(int index);
/// "state_stale,grounding_missing" into out[capacity] (truncated at a whole name).
void reasons_to_text(ReasonSet reasons, char* out, std::size_t capacity);

enum class HealthState : std::uint8_t { kOk = 0, kDegraded = 1, kHolding = 2, kFault = 3 };
enum class ChunkKind : std::uint8_t { kHold = 0, kMotion = 1 };
enum class CoordMode : std::uint8_t { kPixels = 0, kNormalized1000 = 1 };
enum class PointRole : std::uint8_t { kTarget = 0, kPlacement = 1 };
enum class VlDtype : std::uint8_t { kF32 = 0, kBf16 = 1, kF16 = 2 };

struct RobotState {
  std::int64_t stamp_ns = 0;
  double tcp_position_m[3] = {};  ///< base frame
  double tcp_rotvec_rad[3] = {};
  double finger_width_m[2] = {};
  bool estop = false;  ///< the arm's emergency stop is engaged
  bool fault = false;  ///< the arm reports a fault
};

struct Instruction {
  std::uint64_t episode_id = 0;
};

struct GroundingPoint {
  double u = 0, v = 0;
  std::uint8_t role = 0;  ///< raw PointRole value as received
};

/// A VLM grounding as received: two points, the VLM's raw reply, or both (the bridge sends both). A reply
/// is always parsed by the pipeline itself (it is the trust boundary), and the points must agree with it.
struct Grounding {
  std::int64_t source_stamp_ns = 0;  ///< stamp of the VLM image it answers
  std::uint64_t episode_id = 0;
  std::uint32_t image_width = 0, image_height = 0;  ///< 0 × 0: not stated
  std::uint8_t coord_mode = 0;                      ///< raw CoordMode value as received
  std::uint32_t num_points = 0;
  GroundingPoint points[2];
  std::uint32_t reply_length = 0;
  char reply[kMaxReplyBytes] = {};
  std::uint8_t reply_format = 0;  ///< raw vlm::ReplyFormat value as received (0: Qwen3-VL)
};

/// A VL feature sample as received (a view: the pointers stay owned by the caller's sample).
struct VlFeaturesView {
  std::int64_t stamp_ns = 0;
  std::uint64_t episode_id = 0;
  std::uint32_t num_tokens = 0, width = 0;
  std::uint8_t dtype = 0;                        ///< raw VlDtype value as received
  const std::uint8_t* image_mask = nullptr;      ///< [mask_capacity]
  const std::uint8_t* attention_mask = nullptr;  ///< [mask_capacity]
  std::size_t mask_capacity = 0;
  const std::uint8_t* data = nullptr;  ///< [data_capacity] bytes
  std::uint32_t data_length = 0;
  std::size_t data_capacity = 0;
};

/// What the arm receives (ActionChunk on the wire, minus the publish stamp the node adds).
struct ActionChunk {
  std::uint64_t seq = 0;
  std::int64_t observation_stamp_ns = 0;  ///< stamp of the robot state the chunk is relative to
  std::int64_t valid_until_ns = 0;        ///< nothing of the chunk may run after this (0 in a hold: nothing to run)
  std::uint64_t episode_id = 0;
  ChunkKind kind = ChunkKind::kHold;
  bool reference_valid = false;  ///< false: no trustworthy robot state, the reference pose is zeros
  double reference_position_m[3] = {};
  double reference_rotvec_rad[3] = {};
  std::uint16_t horizon = 0, action_dim = 0;
  float dt_s = 0;
  float actions[kMaxChunkValues] = {};  ///< [horizon][action_dim]: dx dy dz rx ry rz gripper …
  Subgoal subgoal = Subgoal::kReachTarget;
  double target_point_m[3] = {};  ///< the active sub-goal's point, base frame
  double displacement_m[3] = {};  ///< d = p_active − p_gripper
  std::uint32_t inference_latency_us = 0;
};

}  // namespace pointact::pipeline
