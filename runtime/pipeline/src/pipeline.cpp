#include "pointact/pipeline/pipeline.h"

#include <cmath>
#include <cstdarg>
#include <cstdio>
#include <cstring>

#include "pointact/core/clock.h"
#include "pointact/core/finite.h"
#include "pointact/pipeline/flow_noise.h"
#include "pointact/pipeline/grounding.h"
#include "pointact/pipeline/state_check.h"

namespace pointact::pipeline {

namespace {

// The robot state pointactd feeds is method.md §3's 8-D layout; the model must have been trained on it.
constexpr int kRawState = 8;
constexpr int kMinActionDim = 7;  // dx dy dz rx ry rz gripper

bool within(std::int64_t age_ns, std::int64_t limit_ns) { return age_ns <= limit_ns && age_ns >= -limit_ns; }

}  // namespace

Status Pipeline::init(const PipelineConfig& config, const geometry::Calibration& calibration, const Normalization& norm,
                      int horizon, int action_dim, int spatial_hidden, kernels::ThreadPool* pool,
                      const core::Clock& clock, std::unique_ptr<Pipeline>* out) {
  if (clock.now_fn == nullptr || clock.monotonic_fn == nullptr) {
    return Status::error(StatusCode::kInvalidArgument, "pipeline: no clock");
  }
  if (config.action_dim < kMinActionDim || config.action_dim > static_cast<int>(norm.action_min.size()) ||
      config.action_dim > action_dim) {
    return Status::error(StatusCode::kInvalidArgument,
                         "action.dim %d: needs 7 (dx dy dz rx ry rz gripper) up to the %zu action dimensions the "
                         "model's statistics describe",
                         config.action_dim, norm.action_min.size());
  }
  if (static_cast<std::size_t>(horizon) * config.action_dim > static_cast<std::size_t>(kMaxChunkValues)) {
    return Status::error(StatusCode::kInvalidArgument,
                         "horizon x action.dim exceeds ActionChunk's capacity of %d values", kMaxChunkValues);
  }
  POINTACT_RETURN_IF_ERROR(models::check_normalization(norm));
  POINTACT_RETURN_IF_ERROR(safety::validate_envelope(config.envelope));
  if (config.grounding_max_age_ns <= 0 || config.grounding_before_episode_ns < 0 || config.chunk_validity_ns < 0) {
    return Status::error(StatusCode::kInvalidArgument,
                         "pipeline: grounding_max_age must be > 0, grounding_before_episode and chunk_validity >= 0");
  }
  if (spatial_hidden == 0 && !config.allow_no_spatial_mlp) {
    return Status::error(StatusCode::kInvalidArgument,
                         "the model has no spatial MLP: pointactd runs the grounded-point method and needs one "
                         "(convert with --spatial-mlp; model.allow_no_spatial_mlp: true runs it as a baseline)");
  }
  std::unique_ptr<Pipeline> p(new Pipeline());
  p->config_ = config;
  p->calib_ = calibration;
  p->norm_ = norm;
  p->pool_ = pool;
  p->clock_ = clock;
  p->subgoal_ = SubgoalTracker(config.subgoal);
  p->depth_scratch_.resize(static_cast<std::size_t>(calibration.color.width) * calibration.color.height);
  p->noise_.assign(static_cast<std::size_t>(horizon) * action_dim, 0.0f);
  p->raw_chunk_.assign(static_cast<std::size_t>(horizon) * action_dim, 0.0f);
  p->displacement_.assign(3, 0.0f);
  *out = std::move(p);
  return Status::ok();
}

Status Pipeline::create(const PipelineConfig& config, const geometry::Calibration& calibration,
                        std::unique_ptr<models::Gr00tHead> head, const Normalization& norm, kernels::ThreadPool* pool,
                        const core::Clock& clock, std::unique_ptr<Pipeline>* out) {
  if (!head) return Status::error(StatusCode::kInvalidArgument, "pipeline: no head");
  const models::Gr00tHeadDims& d = head->dims();
  if (static_cast<int>(norm.state_min.size()) != kRawState) {
    return Status::error(StatusCode::kInvalidArgument,
                         "model statistics describe a %zu-D state; pointactd feeds 8-D robot state (TCP position 3, "
                         "rotation vector 3, finger widths 2)",
                         norm.state_min.size());
  }
  if (d.state_dim < kRawState) {
    return Status::error(StatusCode::kInvalidArgument,
                         "the model's state input is %d wide, below pointactd's 8-D robot state", d.state_dim);
  }
  POINTACT_RETURN_IF_ERROR(
      init(config, calibration, norm, d.horizon, d.action_dim, d.spatial_hidden, pool, clock, out));
  (*out)->state_.assign(static_cast<std::size_t>(d.state_dim), 0.0f);
  (*out)->head_ = std::move(head);
  return Status::ok();
}

Status Pipeline::create(const PipelineConfig& config, const geometry::Calibration& calibration,
                        std::unique_ptr<models::Pi05Head> head, const Normalization& norm, kernels::ThreadPool* pool,
                        const core::Clock& clock, std::unique_ptr<Pipeline>* out) {
  if (!head) return Status::error(StatusCode::kInvalidArgument, "pipeline: no head");
  const models::Pi05HeadDims& d = head->dims();
  if (d.depth > kMaxPrefixLayers) {
    return Status::error(StatusCode::kInvalidArgument,
                         "the π0.5 expert has %d layers; the prefix K/V topic carries at most %d per observation",
                         d.depth, kMaxPrefixLayers);
  }
  POINTACT_RETURN_IF_ERROR(
      init(config, calibration, norm, d.horizon, d.action_dim, d.spatial_hidden, pool, clock, out));
  (*out)->pi05_ = std::move(head);
  return Status::ok();
}

PrefixKvShape Pipeline::prefix_shape() const {
  const models::Pi05HeadDims& d = pi05_->dims();
  return PrefixKvShape{d.depth, d.kv_heads * d.head_dim, d.max_prefix_tokens};
}

void Pipeline::block(TickReport* r, Reason reason, const char* fmt, ...) {
  r->reasons |= bit(reason);
  if (r->blocking == 0) {
    va_list ap;
    va_start(ap, fmt);
    std::vsnprintf(r->detail, sizeof r->detail, fmt, ap);
    va_end(ap);
  }
  r->blocking |= bit(reason);
}

void Pipeline::handle_grounding(const Grounding& g, const sensors::DepthHistory* depth) {
  const geometry::Intrinsics& k = calib_.color;
  GroundingPixels px;
  GroundingVerdict v = validate_grounding(g, have_episode_, subgoal_.episode_id(), k.width, k.height, &px);
  if (v.reason == 0 && g.source_stamp_ns < episode_start_ns_ - config_.grounding_before_episode_ns) {
    v.reason = bit(Reason::kGroundingStale);
    std::snprintf(v.detail, sizeof v.detail,
                  "grounding answers an image taken %.1f s before episode %llu began: an old reply cannot set this "
                  "episode's target",
                  static_cast<double>(episode_start_ns_ - g.source_stamp_ns) / 1e9,
                  static_cast<unsigned long long>(subgoal_.episode_id()));
  }
  double target[3], placement[3];
  if (v.reason == 0) {
    std::int64_t found = 0;
    const std::int64_t tol = config_.grounding_frame_tolerance_ns;
    if (depth == nullptr) {
      v.reason = bit(Reason::kGroundingNoFrame);
      std::snprintf(v.detail, sizeof v.detail,
                    "no camera configured (sensor.source: none): a grounding cannot be lifted without depth");
    } else if (!depth->copy_nearest(g.source_stamp_ns, tol, depth_scratch_.data(), &found)) {
      v.reason = bit(Reason::kGroundingNoFrame);
      const double off_ms = std::fabs(static_cast<double>(found - g.source_stamp_ns)) / 1e6;
      if (found == 0) {
        std::snprintf(v.detail, sizeof v.detail, "no depth frame received yet for grounding image %lld",
                      static_cast<long long>(g.source_stamp_ns));
      } else if (off_ms * 1e6 > static_cast<double>(tol)) {
        std::snprintf(v.detail, sizeof v.detail,
                      "no depth frame within %.0f ms of the grounding's image stamp %lld (nearest %.0f ms away; "
                      "history too short or the stamp is not one pointactd published?)",
                      static_cast<double>(tol) / 1e6, static_cast<long long>(g.source_stamp_ns), off_ms);
      } else {
        std::snprintf(v.detail, sizeof v.detail,
                      "the depth frame of grounding image %lld was overwritten while being read (camera faster than "
                      "the depth history can hold?)",
                      static_cast<long long>(g.source_stamp_ns));
      }
    } else {
      v = lift_grounding_point(px.uv[0], px.mode, "target", g.source_stamp_ns, depth_scratch_.data(), calib_,
                               config_.depth, target);
      if (v.reason == 0) {
        v = lift_grounding_point(px.uv[1], px.mode, "placement", g.source_stamp_ns, depth_scratch_.data(), calib_,
                                 config_.depth, placement);
      }
    }
  }
  grounding_reject_ = v.reason;
  std::memcpy(grounding_detail_, v.detail, sizeof grounding_detail_);
  if (v.reason == 0) {
    std::memcpy(p_target_m_, target, sizeof target);
    std::memcpy(p_placement_m_, placement, sizeof placement);
    have_targets_ = true;
    grounding_stamp_ns_ = g.source_stamp_ns;
    return;
  }
  ++rejected_;
  if (!config_.keep_grounding_on_reject) have_targets_ = false;
}

bool Pipeline::check_state(const RobotState* s, std::int64_t now, TickReport* r) {
  if (s == nullptr) {
    block(r, Reason::kStateMissing, "no robot state received yet");
    return false;
  }
  const StateVerdict v = validate_robot_state(*s, now, config_.state_max_age_ns, config_.envelope);
  if (v.ok) return true;
  if (v.reason == Reason::kStateInvalid) ++rejected_;
  block(r, v.reason, "%s", v.detail);
  return false;
}

// The checks every backbone sample gets, whichever head consumes it: a time, fresh, this episode's.
void Pipeline::check_backbone_sample(const char* what, std::int64_t stamp_ns, std::uint64_t episode_id,
                                     std::int64_t now, TickReport* r) {
  if (!core::plausible_stamp(stamp_ns)) {
    block(r, Reason::kFeaturesInvalid, "%s stamp %lld ns is not a time", what, static_cast<long long>(stamp_ns));
  } else if (!within(now - stamp_ns, config_.features_max_age_ns)) {
    block(r, Reason::kFeaturesStale, "%s are %.1f ms old (limit %.1f ms)", what,
          static_cast<double>(now - stamp_ns) / 1e6, static_cast<double>(config_.features_max_age_ns) / 1e6);
  } else if (have_episode_ && episode_id != subgoal_.episode_id()) {
    block(r, Reason::kFeaturesOtherEpisode, "%s are for episode %llu, the current episode is %llu", what,
          static_cast<unsigned long long>(episode_id), static_cast<unsigned long long>(subgoal_.episode_id()));
  }
}

void Pipeline::check_features(const VlFeaturesFrame* f, std::int64_t now, TickReport* r) {
  if (f == nullptr) {
    block(r, Reason::kFeaturesMissing, "no VL features received yet");
  } else if (!f->valid) {
    block(r, Reason::kFeaturesInvalid, "%s", f->problem);
  } else {
    check_backbone_sample("VL features", f->stamp_ns, f->episode_id, now, r);
  }
}

void Pipeline::check_prefix(const PrefixKvFrame* f, std::int64_t now, TickReport* r) {
  if (f == nullptr) {
    block(r, Reason::kFeaturesMissing, "no prefix K/V received yet (π0.5: the backbone's KV cache)");
  } else if (!f->valid) {
    block(r, Reason::kFeaturesInvalid, "%s", f->problem);
  } else {
    check_backbone_sample("prefix K/V", f->stamp_ns, f->episode_id, now, r);
  }
}

bool Pipeline::run_head(const RobotState& s, const VlFeaturesFrame& f, TickReport* r) {
  const models::Gr00tHeadDims& d = head_->dims();
  ActionChunk& chunk = r->chunk;
  for (int i = 0; i < 3; ++i) displacement_[static_cast<std::size_t>(i)] = static_cast<float>(chunk.displacement_m[i]);
  const double raw[kRawState] = {s.tcp_position_m[0], s.tcp_position_m[1], s.tcp_position_m[2], s.tcp_rotvec_rad[0],
                                 s.tcp_rotvec_rad[1], s.tcp_rotvec_rad[2], s.finger_width_m[0], s.finger_width_m[1]};
  for (std::size_t i = 0; i < kRawState; ++i) {
    state_[i] = static_cast<float>(normalize_min_max(raw[i], norm_.state_min[i], norm_.state_max[i]));
  }
  fill_flow_noise(config_.noise_seed, seq_, noise_.data(), noise_.size());

  models::Gr00tHeadInputs hin;
  hin.state = state_.data();
  hin.vl = f.data.data();
  hin.num_vl = f.num_tokens;
  hin.image_mask = f.image_mask;
  hin.attention_mask = f.attention_mask;
  hin.noise = noise_.data();
  hin.displacement_m = displacement_.data();
  hin.vl_sample_id = f.sample_id;
  const std::int64_t t0 = clock_.monotonic();
  const Status st = head_->run(hin, raw_chunk_.data(), pool_);
  const std::int64_t t1 = clock_.monotonic();
  r->timing.head_ns = t1 - t0;
  chunk.inference_latency_us = static_cast<std::uint32_t>(r->timing.head_ns / 1000);
  if (!st.is_ok()) {
    block(r, Reason::kHeadFailed, "head: %s", st.message());
    return false;
  }
  return finish_chunk(d.horizon, d.action_dim, r);
}

bool Pipeline::run_pi05(const PrefixKvFrame& f, TickReport* r) {
  const models::Pi05HeadDims& d = pi05_->dims();
  ActionChunk& chunk = r->chunk;
  for (int i = 0; i < 3; ++i) displacement_[static_cast<std::size_t>(i)] = static_cast<float>(chunk.displacement_m[i]);
  fill_flow_noise(config_.noise_seed, seq_, noise_.data(), noise_.size());
  models::Pi05HeadInputs hin;
  hin.prefix.k = f.k.data();
  hin.prefix.v = f.v.data();
  hin.prefix.type = f.bf16 ? models::KvType::kBF16 : models::KvType::kF16;
  hin.prefix.num_tokens = f.num_tokens;
  hin.prefix.valid = f.token_valid.data();
  hin.prefix.sample_id = f.sample_id;
  hin.noise = noise_.data();
  hin.displacement_m = displacement_.data();
  const std::int64_t t0 = clock_.monotonic();
  const Status st = pi05_->run(hin, raw_chunk_.data(), pool_);
  r->timing.head_ns = clock_.monotonic() - t0;
  chunk.inference_latency_us = static_cast<std::uint32_t>(r->timing.head_ns / 1000);
  if (!st.is_ok()) {
    block(r, Reason::kHeadFailed, "head: %s", st.message());
    return false;
  }
  return finish_chunk(d.horizon, d.action_dim, r);
}

bool Pipeline::finish_chunk(int horizon, int action_dim, TickReport* r) {
  ActionChunk& chunk = r->chunk;
  const std::int64_t t1 = clock_.monotonic();
  // Finite inputs can still overflow inside the head (e.g. VL features near FLT_MAX): never publish NaN.
  const int n = horizon * action_dim;
  for (int i = 0; i < n; ++i) {
    if (!std::isfinite(raw_chunk_[static_cast<std::size_t>(i)])) {
      block(r, Reason::kHeadFailed, "head output holds a NaN or infinity (step %d, dimension %d): inputs out of range?",
            i / action_dim, i % action_dim);
      return false;
    }
  }
  // Unnormalise into method.md §3's layout: relative EE (position, rotation vector), then gripper.
  const int A = config_.action_dim;
  for (int t = 0; t < horizon; ++t) {
    for (int c = 0; c < A; ++c) {
      const auto ci = static_cast<std::size_t>(c);
      const double y = raw_chunk_[static_cast<std::size_t>(t) * action_dim + ci];
      chunk.actions[t * A + c] = static_cast<float>(unnormalize_min_max(y, norm_.action_min[ci], norm_.action_max[ci]));
    }
  }
  chunk.kind = ChunkKind::kMotion;
  chunk.horizon = static_cast<std::uint16_t>(horizon);
  r->timing.output_ns = clock_.monotonic() - t1;  // the finite check and unnormalisation
  return true;
}

void Pipeline::check_output(TickReport* r) {
  ActionChunk& chunk = r->chunk;
  const std::int64_t t0 = clock_.monotonic();
  const std::int64_t horizon_ns = static_cast<std::int64_t>(static_cast<double>(chunk.horizon) * chunk.dt_s * 1e9);
  const std::int64_t valid_ns =
      config_.chunk_validity_ns > 0 && config_.chunk_validity_ns < horizon_ns ? config_.chunk_validity_ns : horizon_ns;
  chunk.valid_until_ns = chunk.observation_stamp_ns + valid_ns;
  const safety::ChunkView view = safety::view_of_chunk(chunk);
  char detail[kDetailCapacity];
  safety::Violation v = safety::check_chunk(config_.envelope, view, detail, sizeof detail);
  if (v == safety::Violation::kNone &&
      !(core::all_finite(chunk.target_point_m, 3) && core::all_finite(chunk.displacement_m, 3))) {
    v = safety::Violation::kNonFinite;
    std::snprintf(detail, sizeof detail, "the chunk's target point or displacement holds a NaN or infinity");
  }
  if (v != safety::Violation::kNone) {
    ++envelope_violations_;
    const Reason reason = v == safety::Violation::kOutsideWorkspace ? Reason::kOutsideWorkspace
                          : v == safety::Violation::kStepLimit      ? Reason::kStepLimit
                          : v == safety::Violation::kGripperRange   ? Reason::kGripperRange
                                                                    : Reason::kOutputInvalid;
    block(r, reason, "safety envelope: %s", detail);
  }
  r->timing.output_ns += clock_.monotonic() - t0;
}

void Pipeline::finish(std::int64_t now, std::int64_t t0, const TickInputs& in, TickReport* r) {
  r->motion = r->chunk.kind == ChunkKind::kMotion;
  // A hold goes out on every blocked tick with on_blocked: hold, and always once when motion stops, so the
  // arm's newest command is never a motion chunk computed from inputs that are now bad.
  r->publish = r->motion || config_.hold_on_blocked || moved_last_tick_;
  moved_last_tick_ = r->motion;
  r->health = has(r->blocking, Reason::kHeadFailed) || has(r->blocking, Reason::kOutputInvalid) ? HealthState::kFault
              : r->blocking != 0                                                                ? HealthState::kHolding
              : r->reasons != 0                                                                 ? HealthState::kDegraded
                                                                                                : HealthState::kOk;
  r->episode_id = subgoal_.episode_id();
  r->subgoal = subgoal_.active();
  r->has_targets = have_targets_;
  constexpr ReasonSet kGroundingReasons = bit(Reason::kGroundingMissing) | bit(Reason::kGroundingOtherEpisode) |
                                          bit(Reason::kGroundingMalformed) | bit(Reason::kGroundingOutsideImage) |
                                          bit(Reason::kGroundingNoDepth) | bit(Reason::kGroundingNoFrame) |
                                          bit(Reason::kGroundingStale);
  r->grounding_needed = have_episode_ && (r->blocking & kGroundingReasons) != 0;
  if (have_targets_) {
    std::memcpy(r->target_point_m, p_target_m_, sizeof p_target_m_);
    std::memcpy(r->placement_point_m, p_placement_m_, sizeof p_placement_m_);
    r->grounding_age_ns = core::age_ns(now, grounding_stamp_ns_);
  }
  if (in.state != nullptr) r->state_age_ns = core::age_ns(now, in.state->stamp_ns);
  if (in.features != nullptr && !pi05_) r->features_age_ns = core::age_ns(now, in.features->stamp_ns);
  if (in.prefix != nullptr && pi05_) r->features_age_ns = core::age_ns(now, in.prefix->stamp_ns);
  if (in.depth != nullptr && in.depth->newest_stamp_ns() != 0)
    r->depth_age_ns = core::age_ns(now, in.depth->newest_stamp_ns());
  r->rejected_inputs = rejected_;
  r->envelope_violations = envelope_violations_;
  r->timing.total_ns = clock_.monotonic() - t0;
}

bool Pipeline::tick(const TickInputs& in, TickReport* r) {
  const std::int64_t t0 = clock_.monotonic();
  const std::int64_t now = clock_.now();
  // Field by field rather than `*r = TickReport{}`: the report is large and the chunk's actions are
  // zeroed below anyway.
  r->publish = r->motion = r->episode_started = r->subgoal_switched = false;
  r->grounding_received = r->grounding_accepted = r->grounding_needed = r->has_targets = false;
  r->reasons = r->blocking = 0;
  r->detail[0] = '\0';
  r->state_age_ns = r->features_age_ns = r->grounding_age_ns = r->depth_age_ns = -1;
  std::memset(r->target_point_m, 0, sizeof r->target_point_m);  // valid only with has_targets
  std::memset(r->placement_point_m, 0, sizeof r->placement_point_m);
  r->timing = TickTiming{};
  ActionChunk& chunk = r->chunk;
  chunk = ActionChunk{};  // a hold carries no stale numbers from the previous tick
  chunk.seq = ++seq_;
  chunk.action_dim = static_cast<std::uint16_t>(config_.action_dim);
  chunk.dt_s = config_.dt_s;

  // Episode: a new instruction (new episode id) resets the sub-goal and forgets the held points.
  if (in.instruction == nullptr) {
    block(r, Reason::kInstructionMissing, "no instruction received yet");
  } else if (!have_episode_ || in.instruction->episode_id != subgoal_.episode_id()) {
    subgoal_.reset(in.instruction->episode_id);
    have_episode_ = true;
    episode_start_ns_ = now;
    have_targets_ = false;
    grounding_reject_ = 0;
    r->episode_started = true;
  }
  chunk.episode_id = subgoal_.episode_id();
  const bool state_ok = check_state(in.state, now, r);
  if (pi05_) {
    check_prefix(in.prefix, now, r);
  } else {
    check_features(in.features, now, r);
  }
  if (in.depth != nullptr) {
    const std::int64_t newest = in.depth->newest_stamp_ns();
    // Held targets stay valid: stale depth only degrades.
    if (newest == 0 || core::age_ns(now, newest) > config_.depth_max_age_ns) r->reasons |= bit(Reason::kDepthStale);
  }
  const std::int64_t t1 = clock_.monotonic();
  r->timing.checks_ns = t1 - t0;

  if (in.new_grounding != nullptr) {
    r->grounding_received = true;
    handle_grounding(*in.new_grounding, in.depth);
    r->grounding_accepted = grounding_reject_ == 0;
  }
  if (!have_targets_) {
    if (grounding_reject_ != 0) {
      r->reasons |= grounding_reject_;
      if (r->blocking == 0) std::memcpy(r->detail, grounding_detail_, sizeof r->detail);
      r->blocking |= grounding_reject_;
    } else {
      block(r, Reason::kGroundingMissing, "no grounding for episode %llu yet",
            static_cast<unsigned long long>(subgoal_.episode_id()));
    }
  } else {
    if (grounding_reject_ != 0) r->reasons |= grounding_reject_;  // kept the previous grounding (config): say so
    const std::int64_t age = now - grounding_stamp_ns_;
    if (age > config_.grounding_max_age_ns) {
      block(r, Reason::kGroundingStale, "the grounding is %.1f s old (limit %.1f s): the VLM must point again",
            static_cast<double>(age) / 1e9, static_cast<double>(config_.grounding_max_age_ns) / 1e9);
    }
  }
  const std::int64_t t2 = clock_.monotonic();
  r->timing.grounding_ns = t2 - t1;

  const RobotState* s = in.state;
  if (state_ok && have_episode_) {
    r->subgoal_switched = subgoal_.update(s->finger_width_m[0] + s->finger_width_m[1], s->tcp_position_m[2]).switched;
  }
  chunk.subgoal = subgoal_.active();
  const double* p_active = subgoal_.active() == Subgoal::kReachTarget ? p_target_m_ : p_placement_m_;
  for (int i = 0; i < 3; ++i) chunk.target_point_m[i] = have_targets_ ? p_active[i] : 0.0;
  // Only a checked state (finite, fresh, no fault) is a reference pose; otherwise a hold says it has none.
  if (state_ok) {
    chunk.observation_stamp_ns = s->stamp_ns;
    chunk.reference_valid = true;
    std::memcpy(chunk.reference_position_m, s->tcp_position_m, sizeof chunk.reference_position_m);
    std::memcpy(chunk.reference_rotvec_rad, s->tcp_rotvec_rad, sizeof chunk.reference_rotvec_rad);
  }
  if (r->blocking == 0) {
    // d = p_t − p_g in the base frame, recomputed every tick from the fresh TCP position.
    for (int i = 0; i < 3; ++i) chunk.displacement_m[i] = p_active[i] - s->tcp_position_m[i];
    if (pi05_ ? run_pi05(*in.prefix, r) : run_head(*s, *in.features, r)) check_output(r);
  }
  if (r->blocking != 0) {
    // A blocked chunk is a hold: no actions, no d, no validity.
    chunk.kind = ChunkKind::kHold;
    if (chunk.horizon != 0) {
      std::memset(chunk.actions, 0, sizeof(float) * chunk.horizon * chunk.action_dim);
      chunk.horizon = 0;
    }
    chunk.valid_until_ns = 0;
    std::memset(chunk.displacement_m, 0, sizeof chunk.displacement_m);
    if (!core::all_finite(chunk.target_point_m, 3)) {  // lifted points are finite, but a hold must never carry NaN
      std::memset(chunk.target_point_m, 0, sizeof chunk.target_point_m);
    }
  }
  finish(now, t0, in, r);
  return r->motion;
}

ActionChunk Pipeline::shutdown_hold() {
  ActionChunk hold;
  hold.seq = ++seq_;
  hold.kind = ChunkKind::kHold;
  hold.episode_id = subgoal_.episode_id();
  hold.action_dim = static_cast<std::uint16_t>(config_.action_dim);
  hold.dt_s = config_.dt_s;
  return hold;
}

}  // namespace pointact::pipeline
