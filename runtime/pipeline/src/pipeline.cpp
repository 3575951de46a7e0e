#include "pointact/pipeline/pipeline.h"

#include <cmath>
#include <cstdarg>
#include <cstdio>
#include <cstring>

#include "pointact/core/clock.h"
#include "pointact/geometry/lift.h"
#include "pointact/pipeline/vlm_reply.h"

namespace pointact::pipeline {

namespace {

using HC = std::uint32_t;
constexpr HC kStateMissing = pointact_msgs_msg_Health_Constants_REASON_STATE_MISSING;
constexpr HC kStateStale = pointact_msgs_msg_Health_Constants_REASON_STATE_STALE;
constexpr HC kStateInvalid = pointact_msgs_msg_Health_Constants_REASON_STATE_INVALID;
constexpr HC kFeaturesMissing = pointact_msgs_msg_Health_Constants_REASON_FEATURES_MISSING;
constexpr HC kFeaturesStale = pointact_msgs_msg_Health_Constants_REASON_FEATURES_STALE;
constexpr HC kFeaturesInvalid = pointact_msgs_msg_Health_Constants_REASON_FEATURES_INVALID;
constexpr HC kFeaturesOtherEpisode = pointact_msgs_msg_Health_Constants_REASON_FEATURES_OTHER_EPISODE;
constexpr HC kInstructionMissing = pointact_msgs_msg_Health_Constants_REASON_INSTRUCTION_MISSING;
constexpr HC kGroundingMissing = pointact_msgs_msg_Health_Constants_REASON_GROUNDING_MISSING;
constexpr HC kGroundingOtherEpisode = pointact_msgs_msg_Health_Constants_REASON_GROUNDING_OTHER_EPISODE;
constexpr HC kGroundingMalformed = pointact_msgs_msg_Health_Constants_REASON_GROUNDING_MALFORMED;
constexpr HC kGroundingOutsideImage = pointact_msgs_msg_Health_Constants_REASON_GROUNDING_OUTSIDE_IMAGE;
constexpr HC kGroundingNoDepth = pointact_msgs_msg_Health_Constants_REASON_GROUNDING_NO_DEPTH;
constexpr HC kGroundingNoFrame = pointact_msgs_msg_Health_Constants_REASON_GROUNDING_NO_FRAME;
constexpr HC kDepthStale = pointact_msgs_msg_Health_Constants_REASON_DEPTH_STALE;
constexpr HC kRobotFault = pointact_msgs_msg_Health_Constants_REASON_ROBOT_FAULT;
constexpr HC kHeadFailed = pointact_msgs_msg_Health_Constants_REASON_HEAD_FAILED;

bool all_finite(const double* v, int n) {
  for (int i = 0; i < n; ++i) {
    if (!std::isfinite(v[i])) return false;
  }
  return true;
}

// splitmix64 → Box-Muller: a deterministic standard normal stream without allocation.
struct Rng {
  std::uint64_t s;
  std::uint64_t next() {
    std::uint64_t z = (s += 0x9E3779B97F4A7C15ull);
    z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
    z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
    return z ^ (z >> 31);
  }
  double uniform() { return (static_cast<double>(next() >> 11) + 0.5) * (1.0 / 9007199254740992.0); }
};

void fill_normal(Rng* rng, float* out, std::size_t n) {
  for (std::size_t i = 0; i < n; i += 2) {
    const double r = std::sqrt(-2.0 * std::log(rng->uniform())), a = 6.283185307179586 * rng->uniform();
    out[i] = static_cast<float>(r * std::cos(a));
    if (i + 1 < n) out[i + 1] = static_cast<float>(r * std::sin(a));
  }
}

}  // namespace

std::unique_ptr<Pipeline> Pipeline::create(const PipelineConfig& config, const geometry::Calibration& calibration,
                                           std::unique_ptr<models::Gr00tHead> head, const Normalization& norm,
                                           kernels::ThreadPool* pool, std::string* error) {
  if (!head) {
    *error = "pipeline: no head";
    return nullptr;
  }
  const models::Gr00tHeadDims& d = head->dims();
  // The robot state pointactd feeds is method.md §3's 8-D layout; the model must have been trained on it.
  constexpr int kRawState = 8;
  if (static_cast<int>(norm.state_min.size()) != kRawState) {
    *error = "model statistics describe a " + std::to_string(norm.state_min.size()) +
             "-D state; pointactd feeds 8-D robot state (TCP position 3, rotation vector 3, finger widths 2)";
    return nullptr;
  }
  if (d.state_dim < kRawState) {
    *error = "the model's state input is " + std::to_string(d.state_dim) + " wide, below pointactd's 8-D robot state";
    return nullptr;
  }
  if (config.action_dim < 7 || config.action_dim > static_cast<int>(norm.action_min.size()) ||
      config.action_dim > d.action_dim) {
    *error = "action.dim " + std::to_string(config.action_dim) + ": needs 7 (dx dy dz rx ry rz gripper) up to the " +
             std::to_string(norm.action_min.size()) + " action dimensions the model's statistics describe";
    return nullptr;
  }
  if (static_cast<std::size_t>(d.horizon) * config.action_dim > pointact_msgs_msg_ActionChunk_Constants_ACTIONS_CAPACITY) {
    *error = "horizon x action.dim exceeds ActionChunk's capacity of 1024 values";
    return nullptr;
  }
  if (d.spatial_hidden == 0) {
    *error = "the model has no spatial MLP: pointactd runs the grounded-point method and needs one "
             "(convert with --spatial-mlp)";
    return nullptr;
  }
  std::unique_ptr<Pipeline> p(new Pipeline());
  p->config_ = config;
  p->calib_ = calibration;
  p->norm_ = norm;
  p->pool_ = pool;
  p->subgoal_ = SubgoalTracker(config.subgoal);
  p->depth_scratch_.resize(static_cast<std::size_t>(calibration.color.width) * calibration.color.height);
  p->state_.assign(static_cast<std::size_t>(d.state_dim), 0.0f);
  p->noise_.assign(static_cast<std::size_t>(d.horizon) * d.action_dim, 0.0f);
  p->raw_chunk_.assign(static_cast<std::size_t>(d.horizon) * d.action_dim, 0.0f);
  p->displacement_.assign(3, 0.0f);
  p->head_error_.reserve(1024);  // a failure message must not allocate on the control thread
  p->head_ = std::move(head);
  return p;
}

void Pipeline::block(TickReport* r, std::uint32_t reason, const char* fmt, ...) {
  r->reasons |= reason;
  if (r->blocking == 0) {
    va_list ap;
    va_start(ap, fmt);
    std::vsnprintf(r->detail, sizeof r->detail, fmt, ap);
    va_end(ap);
  }
  r->blocking |= reason;
}

bool Pipeline::lift_point(double u, double v, int coord_mode, const msgs::Grounding& g, double* p_base_m,
                          const char* role) {
  const geometry::Intrinsics& k = calib_.color;
  Eigen::Vector2d uv(u, v);
  if (!std::isfinite(u) || !std::isfinite(v)) {
    grounding_reject_ = kGroundingMalformed;
    std::snprintf(grounding_detail_, sizeof grounding_detail_, "grounding %s point is not finite", role);
    return false;
  }
  if (coord_mode == pointact_msgs_msg_Grounding_Constants_COORD_NORMALIZED_1000) {
    if (geometry::normalized_to_pixel(u, v, k.width, k.height, &uv) != geometry::GeomStatus::kOk) {
      grounding_reject_ = kGroundingOutsideImage;
      std::snprintf(grounding_detail_, sizeof grounding_detail_,
                    "grounding %s point (%.1f, %.1f) is outside the normalised range [0, 1000]", role, u, v);
      return false;
    }
  }
  const geometry::DepthImageView view{depth_scratch_.data(), k.width, k.height, k.width, calib_.depth_scale_m};
  geometry::LiftResult res;
  const geometry::GeomStatus st = geometry::lift(uv, view, k, calib_.T_base_cam, config_.depth, &res);
  if (st != geometry::GeomStatus::kOk) {
    switch (st) {
      case geometry::GeomStatus::kOutsideImage:
      case geometry::GeomStatus::kWindowOutsideImage: grounding_reject_ = kGroundingOutsideImage; break;
      case geometry::GeomStatus::kNoValidDepth:
      case geometry::GeomStatus::kLowCoverage:
      case geometry::GeomStatus::kDepthOutOfRange: grounding_reject_ = kGroundingNoDepth; break;
      default: grounding_reject_ = kGroundingMalformed; break;
    }
    std::snprintf(grounding_detail_, sizeof grounding_detail_,
                  "grounding %s pixel (%.1f, %.1f) of image %lld: %s (%d/%d valid depth pixels)", role, uv.x(), uv.y(),
                  static_cast<long long>(g.source_stamp_ns), geometry::to_string(st), res.depth.valid_count,
                  res.depth.window_count);
    return false;
  }
  for (int i = 0; i < 3; ++i) p_base_m[i] = res.p_base_m[i];
  return true;
}

void Pipeline::handle_grounding(const msgs::Grounding& g, const sensors::DepthHistory* depth, TickReport* r) {
  grounding_reject_ = 0;
  grounding_detail_[0] = '\0';
  const geometry::Intrinsics& k = calib_.color;
  double pts[2][2] = {};
  int roles_seen = 0;
  int coord_mode = g.coord_mode;
  if (!have_episode_ || g.episode_id != subgoal_.episode_id()) {
    grounding_reject_ = kGroundingOtherEpisode;
    std::snprintf(grounding_detail_, sizeof grounding_detail_, "grounding for episode %llu, the current episode is %llu",
                  static_cast<unsigned long long>(g.episode_id), static_cast<unsigned long long>(subgoal_.episode_id()));
  } else if ((g.image_width != 0 || g.image_height != 0) &&
             (static_cast<int>(g.image_width) != k.width || static_cast<int>(g.image_height) != k.height)) {
    grounding_reject_ = kGroundingMalformed;
    std::snprintf(grounding_detail_, sizeof grounding_detail_, "grounding refers to a %ux%u image, the camera's is %dx%d",
                  g.image_width, g.image_height, k.width, k.height);
  } else if (g.num_points == 0) {
    VlmReply reply;
    const std::size_t n = std::min<std::size_t>(g.reply_length, sizeof g.reply);
    if (g.reply_length == 0) {
      grounding_reject_ = kGroundingMalformed;
      std::snprintf(grounding_detail_, sizeof grounding_detail_, "grounding has neither points nor a VLM reply");
    } else if (!parse_vlm_reply(reinterpret_cast<const char*>(g.reply), n, &reply, grounding_detail_,
                                sizeof grounding_detail_)) {
      grounding_reject_ = kGroundingMalformed;
    } else {
      coord_mode = pointact_msgs_msg_Grounding_Constants_COORD_NORMALIZED_1000;
      for (int i = 0; i < 2; ++i) {
        pts[reply.points[i].role][0] = reply.points[i].x;
        pts[reply.points[i].role][1] = reply.points[i].y;
        roles_seen |= 1 << reply.points[i].role;
      }
    }
  } else if (g.num_points != 2 || g.coord_mode > pointact_msgs_msg_Grounding_Constants_COORD_NORMALIZED_1000) {
    grounding_reject_ = kGroundingMalformed;
    std::snprintf(grounding_detail_, sizeof grounding_detail_,
                  "grounding needs 2 points (target, placement) and coord_mode 0 or 1; found %u points, mode %u",
                  g.num_points, g.coord_mode);
  } else {
    for (int i = 0; i < 2; ++i) {
      const msgs::GroundingPoint& p = g.points[i];
      if (p.role > 1 || (roles_seen & (1 << p.role)) != 0) {
        roles_seen = -1;
        break;
      }
      roles_seen |= 1 << p.role;
      pts[p.role][0] = p.u;
      pts[p.role][1] = p.v;
    }
    if (roles_seen != 3) {
      grounding_reject_ = kGroundingMalformed;
      std::snprintf(grounding_detail_, sizeof grounding_detail_, "grounding needs one target and one placement point");
    }
  }
  double target[3], placement[3];
  if (grounding_reject_ == 0) {
    std::int64_t found = 0;
    if (g.source_stamp_ns <= 0) {
      grounding_reject_ = kGroundingMalformed;
      std::snprintf(grounding_detail_, sizeof grounding_detail_,
                    "grounding has no source image stamp (source_stamp_ns = %lld): it must name the VLM image it answers",
                    static_cast<long long>(g.source_stamp_ns));
    } else if (depth == nullptr) {
      grounding_reject_ = kGroundingNoFrame;
      std::snprintf(grounding_detail_, sizeof grounding_detail_,
                    "no camera configured (sensor.source: none): a grounding cannot be lifted without depth");
    } else if (!depth->copy_nearest(g.source_stamp_ns, config_.grounding_frame_tolerance_ns, depth_scratch_.data(), &found)) {
      grounding_reject_ = kGroundingNoFrame;
      const double off_ms = std::fabs(static_cast<double>(found - g.source_stamp_ns)) / 1e6;
      if (found == 0) {
        std::snprintf(grounding_detail_, sizeof grounding_detail_, "no depth frame received yet for grounding image %lld",
                      static_cast<long long>(g.source_stamp_ns));
      } else if (off_ms * 1e6 > static_cast<double>(config_.grounding_frame_tolerance_ns)) {
        std::snprintf(grounding_detail_, sizeof grounding_detail_,
                      "no depth frame within %.0f ms of the grounding's image stamp %lld (nearest %.0f ms away; "
                      "history too short or the stamp is not one pointactd published?)",
                      config_.grounding_frame_tolerance_ns / 1e6, static_cast<long long>(g.source_stamp_ns), off_ms);
      } else {
        std::snprintf(grounding_detail_, sizeof grounding_detail_,
                      "the depth frame of grounding image %lld was overwritten while being read (camera faster than "
                      "the depth history can hold?)", static_cast<long long>(g.source_stamp_ns));
      }
    } else if (lift_point(pts[0][0], pts[0][1], coord_mode, g, target, "target") &&
               lift_point(pts[1][0], pts[1][1], coord_mode, g, placement, "placement")) {
      std::memcpy(p_target_m_, target, sizeof target);
      std::memcpy(p_placement_m_, placement, sizeof placement);
      have_targets_ = true;
      grounding_stamp_ns_ = g.source_stamp_ns;
      r->grounding_accepted = true;
      return;
    }
  }
  ++rejected_;
  if (!config_.keep_grounding_on_reject) have_targets_ = false;
}

bool Pipeline::tick(const TickInputs& in, msgs::ActionChunk* chunk, TickReport* r) {
  const std::int64_t t0 = core::monotonic_ns();
  *r = TickReport{};
  const models::Gr00tHeadDims& d = head_->dims();
  chunk->seq = ++seq_;
  chunk->publish_stamp_ns = 0;
  chunk->kind = pointact_msgs_msg_ActionChunk_Constants_KIND_HOLD;
  chunk->horizon = 0;
  chunk->action_dim = static_cast<std::uint16_t>(config_.action_dim);
  chunk->dt_s = config_.dt_s;
  chunk->inference_latency_us = 0;
  // A hold carries no stale numbers from the slot's previous use.
  std::memset(chunk->actions, 0, sizeof chunk->actions);
  std::memset(chunk->displacement_m, 0, sizeof chunk->displacement_m);
  std::memset(chunk->reference_position_m, 0, sizeof chunk->reference_position_m);
  std::memset(chunk->reference_rotvec_rad, 0, sizeof chunk->reference_rotvec_rad);
  chunk->observation_stamp_ns = 0;

  // Episode: a new instruction (new episode id) resets the sub-goal and forgets the held points.
  if (in.instruction == nullptr) {
    block(r, kInstructionMissing, "no instruction received yet");
  } else if (!have_episode_ || in.instruction->episode_id != subgoal_.episode_id()) {
    subgoal_.reset(in.instruction->episode_id);
    have_episode_ = true;
    have_targets_ = false;
    grounding_reject_ = 0;
  }
  chunk->episode_id = subgoal_.episode_id();

  bool state_ok = false;
  const msgs::RobotState* s = in.state;
  if (s == nullptr) {
    block(r, kStateMissing, "no robot state received yet");
  } else {
    const std::int64_t age = in.now_ns - s->stamp_ns;
    if (!all_finite(s->tcp_position_m, 3) || !all_finite(s->tcp_rotvec_rad, 3) || !all_finite(s->finger_width_m, 2)) {
      ++rejected_;
      block(r, kStateInvalid, "robot state holds a NaN or infinity (TCP pose or finger widths)");
    } else if (age > config_.state_max_age_ns || age < -config_.state_max_age_ns) {
      block(r, kStateStale, "robot state is %.1f ms old (limit %.1f ms)", age / 1e6, config_.state_max_age_ns / 1e6);
    } else if ((s->flags & (pointact_msgs_msg_RobotState_Constants_FLAG_ESTOP | pointact_msgs_msg_RobotState_Constants_FLAG_FAULT)) != 0) {
      block(r, kRobotFault, "the arm reports %s", (s->flags & 1u) != 0 ? "an emergency stop" : "a fault");
    } else {
      state_ok = true;
    }
  }

  const VlFeaturesFrame* f = in.features;
  if (f == nullptr) {
    block(r, kFeaturesMissing, "no VL features received yet");
  } else if (!f->valid) {
    block(r, kFeaturesInvalid, "%s", f->problem);
  } else if (in.now_ns - f->stamp_ns > config_.features_max_age_ns || f->stamp_ns - in.now_ns > config_.features_max_age_ns) {
    block(r, kFeaturesStale, "VL features are %.1f ms old (limit %.1f ms)", (in.now_ns - f->stamp_ns) / 1e6,
          config_.features_max_age_ns / 1e6);
  } else if (have_episode_ && f->episode_id != subgoal_.episode_id()) {
    block(r, kFeaturesOtherEpisode, "VL features are for episode %llu, the current episode is %llu",
          static_cast<unsigned long long>(f->episode_id), static_cast<unsigned long long>(subgoal_.episode_id()));
  }
  if (in.depth != nullptr) {
    const std::int64_t newest = in.depth->newest_stamp_ns();
    if (newest == 0 || in.now_ns - newest > config_.depth_max_age_ns) r->reasons |= kDepthStale;  // held targets stay valid
  }
  const std::int64_t t1 = core::monotonic_ns();
  r->timing.checks_ns = t1 - t0;

  if (in.new_grounding != nullptr) handle_grounding(*in.new_grounding, in.depth, r);
  if (!have_targets_) {
    if (grounding_reject_ != 0) {
      block(r, grounding_reject_, "%s", grounding_detail_);
    } else {
      block(r, kGroundingMissing, "no grounding for episode %llu yet", static_cast<unsigned long long>(subgoal_.episode_id()));
    }
  } else if (grounding_reject_ != 0) {
    r->reasons |= grounding_reject_;  // kept the previous grounding (config): say so, but move
  }
  const std::int64_t t2 = core::monotonic_ns();
  r->timing.grounding_ns = t2 - t1;

  if (state_ok && have_episode_) {
    r->subgoal_switched = subgoal_.update(s->finger_width_m[0] + s->finger_width_m[1], s->tcp_position_m[2]).switched;
  }
  chunk->subgoal = static_cast<std::uint8_t>(subgoal_.active());
  const double* p_active = subgoal_.active() == Subgoal::kReachTarget ? p_target_m_ : p_placement_m_;
  for (int i = 0; i < 3; ++i) chunk->target_point_m[i] = have_targets_ ? p_active[i] : 0.0;
  if (s != nullptr) {
    chunk->observation_stamp_ns = s->stamp_ns;
    std::memcpy(chunk->reference_position_m, s->tcp_position_m, sizeof chunk->reference_position_m);
    std::memcpy(chunk->reference_rotvec_rad, s->tcp_rotvec_rad, sizeof chunk->reference_rotvec_rad);
  }
  if (r->blocking != 0) {
    r->timing.total_ns = core::monotonic_ns() - t0;
    return false;
  }

  // d = p_t − p_g in the base frame, recomputed every tick from the fresh TCP position.
  for (int i = 0; i < 3; ++i) {
    chunk->displacement_m[i] = p_active[i] - s->tcp_position_m[i];
    displacement_[static_cast<std::size_t>(i)] = static_cast<float>(chunk->displacement_m[i]);
  }
  const double raw[8] = {s->tcp_position_m[0], s->tcp_position_m[1], s->tcp_position_m[2], s->tcp_rotvec_rad[0],
                         s->tcp_rotvec_rad[1], s->tcp_rotvec_rad[2], s->finger_width_m[0], s->finger_width_m[1]};
  for (int i = 0; i < 8; ++i) {
    state_[static_cast<std::size_t>(i)] = static_cast<float>(normalize_min_max(raw[i], norm_.state_min[static_cast<std::size_t>(i)], norm_.state_max[static_cast<std::size_t>(i)]));
  }
  Rng rng{config_.noise_seed ^ (seq_ * 0xD1B54A32D192ED03ull)};
  fill_normal(&rng, noise_.data(), noise_.size());

  models::Gr00tHeadInputs hin;
  hin.state = state_.data();
  hin.vl = f->data.data();
  hin.num_vl = f->num_tokens;
  hin.image_mask = f->image_mask;
  hin.attention_mask = f->attention_mask;
  hin.noise = noise_.data();
  hin.displacement_m = displacement_.data();
  hin.vl_sample_id = f->sample_id;
  const std::int64_t t3 = core::monotonic_ns();
  const bool ok = head_->run(hin, raw_chunk_.data(), pool_, &head_error_);
  const std::int64_t t4 = core::monotonic_ns();
  r->timing.head_ns = t4 - t3;
  chunk->inference_latency_us = static_cast<std::uint32_t>((t4 - t3) / 1000);
  if (!ok) {
    block(r, kHeadFailed, "head: %s", head_error_.c_str());
    r->timing.total_ns = core::monotonic_ns() - t0;
    return false;
  }
  // Finite inputs can still overflow inside the head (e.g. VL features near FLT_MAX): never publish NaN.
  for (int i = 0; i < d.horizon * d.action_dim; ++i) {
    if (!std::isfinite(raw_chunk_[static_cast<std::size_t>(i)])) {
      block(r, kHeadFailed, "head output holds a NaN or infinity (step %d, dimension %d): inputs out of range?",
            i / d.action_dim, i % d.action_dim);
      r->timing.total_ns = core::monotonic_ns() - t0;
      return false;
    }
  }

  // Unnormalise into method.md §3's layout: relative EE (position, rotation vector), then gripper.
  const int A = config_.action_dim;
  for (int t = 0; t < d.horizon; ++t) {
    for (int c = 0; c < A; ++c) {
      const double y = raw_chunk_[static_cast<std::size_t>(t) * d.action_dim + c];
      chunk->actions[t * A + c] = static_cast<float>(unnormalize_min_max(y, norm_.action_min[static_cast<std::size_t>(c)], norm_.action_max[static_cast<std::size_t>(c)]));
    }
  }
  chunk->kind = pointact_msgs_msg_ActionChunk_Constants_KIND_MOTION;
  chunk->horizon = static_cast<std::uint16_t>(d.horizon);
  r->motion = true;
  r->timing.output_ns = core::monotonic_ns() - t4;
  r->timing.total_ns = core::monotonic_ns() - t0;
  return true;
}

}  // namespace pointact::pipeline
