#include "msg_convert.h"

#include <algorithm>
#include <cstring>

#include "pointact/vlm/reply_format.h"

namespace pointact::node {

namespace {

template <class A, class B>
constexpr bool same(A a, B b) {
  return static_cast<std::uint32_t>(a) == static_cast<std::uint32_t>(b);
}

static_assert(pipeline::kMaxVlTokens == static_cast<int>(msgs::kVlMaxTokens));
static_assert(pipeline::kMaxChunkValues == static_cast<int>(msgs::kChunkActionsCapacity));
static_assert(pipeline::kMaxReplyBytes == msgs::kReplyCapacity);
static_assert(pipeline::kDetailCapacity == msgs::kHealthDetailCapacity);
static_assert(pipeline::kNumReasons == msgs::kNumReasons);
static_assert(static_cast<std::uint8_t>(vlm::ReplyFormat::kQwen3Vl) == msgs::kReplyFormatQwen3Vl &&
              static_cast<std::uint8_t>(vlm::ReplyFormat::kMolmo) == msgs::kReplyFormatMolmo &&
              static_cast<std::uint8_t>(vlm::ReplyFormat::kGeminiEr) == msgs::kReplyFormatGeminiEr);
static_assert(same(pipeline::ChunkKind::kHold, msgs::ChunkKind::kHold) &&
              same(pipeline::ChunkKind::kMotion, msgs::ChunkKind::kMotion));
static_assert(same(pipeline::Subgoal::kReachTarget, msgs::Subgoal::kReachTarget) &&
              same(pipeline::Subgoal::kTransportToPlacement, msgs::Subgoal::kTransportToPlacement));
static_assert(same(pipeline::HealthState::kOk, msgs::HealthState::kOk) &&
              same(pipeline::HealthState::kDegraded, msgs::HealthState::kDegraded) &&
              same(pipeline::HealthState::kHolding, msgs::HealthState::kHolding) &&
              same(pipeline::HealthState::kFault, msgs::HealthState::kFault));
static_assert(same(pipeline::CoordMode::kPixels, msgs::CoordMode::kPixels) &&
              same(pipeline::CoordMode::kNormalized1000, msgs::CoordMode::kNormalized1000));
static_assert(same(pipeline::PointRole::kTarget, msgs::PointRole::kTarget) &&
              same(pipeline::PointRole::kPlacement, msgs::PointRole::kPlacement));
static_assert(same(pipeline::VlDtype::kF32, msgs::VlDtype::kF32) &&
              same(pipeline::VlDtype::kBf16, msgs::VlDtype::kBf16) &&
              same(pipeline::VlDtype::kF16, msgs::VlDtype::kF16));
static_assert(same(pipeline::Reason::kStateMissing, msgs::Reason::kStateMissing) &&
              same(pipeline::Reason::kStateStale, msgs::Reason::kStateStale) &&
              same(pipeline::Reason::kStateInvalid, msgs::Reason::kStateInvalid) &&
              same(pipeline::Reason::kFeaturesMissing, msgs::Reason::kFeaturesMissing) &&
              same(pipeline::Reason::kFeaturesStale, msgs::Reason::kFeaturesStale) &&
              same(pipeline::Reason::kFeaturesInvalid, msgs::Reason::kFeaturesInvalid) &&
              same(pipeline::Reason::kInstructionMissing, msgs::Reason::kInstructionMissing) &&
              same(pipeline::Reason::kGroundingMissing, msgs::Reason::kGroundingMissing) &&
              same(pipeline::Reason::kGroundingOtherEpisode, msgs::Reason::kGroundingOtherEpisode) &&
              same(pipeline::Reason::kGroundingMalformed, msgs::Reason::kGroundingMalformed) &&
              same(pipeline::Reason::kGroundingOutsideImage, msgs::Reason::kGroundingOutsideImage) &&
              same(pipeline::Reason::kGroundingNoDepth, msgs::Reason::kGroundingNoDepth) &&
              same(pipeline::Reason::kGroundingNoFrame, msgs::Reason::kGroundingNoFrame) &&
              same(pipeline::Reason::kDepthStale, msgs::Reason::kDepthStale) &&
              same(pipeline::Reason::kRobotFault, msgs::Reason::kRobotFault) &&
              same(pipeline::Reason::kHeadFailed, msgs::Reason::kHeadFailed) &&
              same(pipeline::Reason::kOverrun, msgs::Reason::kOverrun) &&
              same(pipeline::Reason::kFeaturesOtherEpisode, msgs::Reason::kFeaturesOtherEpisode) &&
              same(pipeline::Reason::kGroundingStale, msgs::Reason::kGroundingStale) &&
              same(pipeline::Reason::kOutsideWorkspace, msgs::Reason::kOutsideWorkspace) &&
              same(pipeline::Reason::kStepLimit, msgs::Reason::kStepLimit) &&
              same(pipeline::Reason::kGripperRange, msgs::Reason::kGripperRange) &&
              same(pipeline::Reason::kOutputInvalid, msgs::Reason::kOutputInvalid));

}  // namespace

void from_msg(const msgs::RobotState& m, pipeline::RobotState* out) {
  out->stamp_ns = m.stamp_ns;
  std::memcpy(out->tcp_position_m, m.tcp_position_m, sizeof out->tcp_position_m);
  std::memcpy(out->tcp_rotvec_rad, m.tcp_rotvec_rad, sizeof out->tcp_rotvec_rad);
  std::memcpy(out->finger_width_m, m.finger_width_m, sizeof out->finger_width_m);
  out->estop = (m.flags & msgs::kRobotFlagEstop) != 0;
  out->fault = (m.flags & msgs::kRobotFlagFault) != 0;
}

void from_msg(const msgs::Instruction& m, pipeline::Instruction* out) { out->episode_id = m.episode_id; }

void from_msg(const msgs::Grounding& m, pipeline::Grounding* out) {
  out->source_stamp_ns = m.source_stamp_ns;
  out->episode_id = m.episode_id;
  out->image_width = m.image_width;
  out->image_height = m.image_height;
  out->coord_mode = m.coord_mode;
  out->num_points = m.num_points;
  for (int i = 0; i < 2; ++i) {
    out->points[i].u = m.points[i].u;
    out->points[i].v = m.points[i].v;
    out->points[i].role = m.points[i].role;
  }
  // The length is the sender's claim: the pipeline checks it against the capacity.
  out->reply_length = m.reply_length;
  std::memcpy(out->reply, m.reply, std::min(sizeof out->reply, sizeof m.reply));
  out->reply_format = m.reply_format;
}

pipeline::VlFeaturesView view_of(const msgs::VlFeatures& m) {
  pipeline::VlFeaturesView v;
  v.stamp_ns = m.stamp_ns;
  v.episode_id = m.episode_id;
  v.num_tokens = m.num_tokens;
  v.width = m.width;
  v.dtype = m.dtype;
  v.image_mask = m.image_mask;
  v.attention_mask = m.attention_mask;
  v.mask_capacity = sizeof m.image_mask;
  v.data = m.data;
  v.data_length = m.data_length;
  v.data_capacity = sizeof m.data;
  return v;
}

pipeline::PrefixKvLayerView view_of(const msgs::PrefixKv& m) {
  static_assert(static_cast<int>(msgs::PrefixKvDtype::kBf16) == 1 && static_cast<int>(msgs::PrefixKvDtype::kF16) == 2,
                "pipeline/prefix_kv.cpp reads the wire dtype values 1 (bf16) and 2 (f16)");
  static_assert(msgs::kPrefixMaxLayers == static_cast<std::size_t>(pipeline::kMaxPrefixLayers),
                "the assembly keeps one bit per layer of the wire's maximum");
  pipeline::PrefixKvLayerView v;
  v.stamp_ns = m.stamp_ns;
  v.episode_id = m.episode_id;
  v.observation_id = m.observation_id;
  v.layer = m.layer;
  v.num_layers = m.num_layers;
  v.num_tokens = m.num_tokens;
  v.kv_width = m.kv_width;
  v.dtype = m.dtype;
  v.valid = m.valid;
  v.valid_capacity = sizeof m.valid;
  v.data = m.data;
  v.data_length = m.data_length;
  v.data_capacity = sizeof m.data;
  return v;
}

void to_msg(const pipeline::ActionChunk& c, std::int64_t publish_stamp_ns, msgs::ActionChunk* out) {
  out->seq = c.seq;
  out->observation_stamp_ns = c.observation_stamp_ns;
  out->publish_stamp_ns = publish_stamp_ns;
  out->valid_until_ns = c.valid_until_ns;
  out->episode_id = c.episode_id;
  out->kind = static_cast<std::uint8_t>(c.kind);
  out->reference_valid = c.reference_valid ? 1 : 0;
  std::memcpy(out->reference_position_m, c.reference_position_m, sizeof out->reference_position_m);
  std::memcpy(out->reference_rotvec_rad, c.reference_rotvec_rad, sizeof out->reference_rotvec_rad);
  out->horizon = c.horizon;
  out->action_dim = c.action_dim;
  out->dt_s = c.dt_s;
  std::memcpy(out->actions, c.actions, sizeof out->actions);
  out->subgoal = static_cast<std::uint8_t>(c.subgoal);
  std::memcpy(out->target_point_m, c.target_point_m, sizeof out->target_point_m);
  std::memcpy(out->displacement_m, c.displacement_m, sizeof out->displacement_m);
  out->inference_latency_us = c.inference_latency_us;
}

void to_msg(const pipeline::TickReport& r, const HealthCounters& n, std::int64_t stamp_ns, msgs::Health* out) {
  out->stamp_ns = stamp_ns;
  out->state = static_cast<std::uint8_t>(r.health);
  out->reasons = r.reasons;
  out->state_age_ns = r.state_age_ns;
  out->features_age_ns = r.features_age_ns;
  out->grounding_age_ns = r.grounding_age_ns;
  out->depth_age_ns = r.depth_age_ns;
  out->episode_id = r.episode_id;
  out->subgoal = static_cast<std::uint8_t>(r.subgoal);
  out->ticks = n.ticks;
  out->chunks_published = n.chunks_published;
  out->rejected_inputs = r.rejected_inputs;
  out->grounding_request = r.grounding_needed ? r.episode_id : 0;
  out->tick_latency_p50_us = n.tick_p50_us;
  out->tick_latency_p99_us = n.tick_p99_us;
  out->head_latency_p50_us = n.head_p50_us;
  out->head_latency_p99_us = n.head_p99_us;
  msgs::set_text(out->detail, sizeof out->detail, r.detail);
}

}  // namespace pointact::node
