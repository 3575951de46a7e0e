#include "pointact/pipeline/grounding.h"

#include <algorithm>
#include <cmath>
#include <cstdarg>
#include <cstdio>

#include "pointact/core/clock.h"
#include "pointact/geometry/lift.h"
#include "pointact/vlm/vlm_reply.h"

namespace pointact::pipeline {

namespace {

GroundingVerdict refuse(Reason reason, const char* fmt, ...) __attribute__((format(printf, 2, 3)));
GroundingVerdict refuse(Reason reason, const char* fmt, ...) {
  GroundingVerdict v;
  v.reason = bit(reason);
  va_list ap;
  va_start(ap, fmt);
  std::vsnprintf(v.detail, sizeof v.detail, fmt, ap);
  va_end(ap);
  return v;
}

constexpr auto kMaxCoordMode = static_cast<std::uint8_t>(CoordMode::kNormalized1000);
constexpr auto kMaxRole = static_cast<std::uint8_t>(PointRole::kPlacement);

}  // namespace

GroundingVerdict validate_grounding(const Grounding& g, bool have_episode, std::uint64_t episode_id, int image_width,
                                    int image_height, GroundingPixels* out) {
  if (!have_episode || g.episode_id != episode_id) {
    return refuse(Reason::kGroundingOtherEpisode, "grounding for episode %llu, the current episode is %llu",
                  static_cast<unsigned long long>(g.episode_id), static_cast<unsigned long long>(episode_id));
  }
  if ((g.image_width != 0 || g.image_height != 0) &&
      (static_cast<int>(g.image_width) != image_width || static_cast<int>(g.image_height) != image_height)) {
    return refuse(Reason::kGroundingMalformed, "grounding refers to a %ux%u image, the camera's is %dx%d",
                  g.image_width, g.image_height, image_width, image_height);
  }
  int roles_seen = 0;
  if (g.num_points == 0 && g.reply_length == 0) {
    return refuse(Reason::kGroundingMalformed, "grounding has neither points nor a VLM reply");
  }
  if (g.num_points != 0) {
    if (g.num_points != 2 || g.coord_mode > kMaxCoordMode) {
      return refuse(Reason::kGroundingMalformed,
                    "grounding needs 2 points (target, placement) and coord_mode 0 or 1; found %u points, mode %u",
                    g.num_points, g.coord_mode);
    }
    for (const GroundingPoint& p : g.points) {
      if (p.role > kMaxRole || (roles_seen & (1 << p.role)) != 0) {
        return refuse(Reason::kGroundingMalformed, "grounding needs one target and one placement point");
      }
      roles_seen |= 1 << p.role;
      out->uv[p.role][0] = p.u;
      out->uv[p.role][1] = p.v;
    }
    out->mode = static_cast<CoordMode>(g.coord_mode);
  }
  if (g.reply_length != 0) {
    // The VLM's own words decide (pointactd is the trust boundary): the bridge's parsed points, when it
    // sent them too, must say the same.
    if (g.reply_format >= vlm::kNumReplyFormats) {
      return refuse(Reason::kGroundingMalformed,
                    "grounding names reply format %u (known: 0 qwen3vl, 1 molmo, "
                    "2 gemini_er)",
                    g.reply_format);
    }
    if (g.reply_length > sizeof g.reply) {
      return refuse(Reason::kGroundingMalformed, "grounding claims a %u-byte reply; it holds at most %zu",
                    g.reply_length, sizeof g.reply);
    }
    vlm::VlmReply reply;
    GroundingVerdict v;
    const std::size_t n = g.reply_length;
    if (!vlm::parse_vlm_reply(static_cast<vlm::ReplyFormat>(g.reply_format), g.reply, n, &reply, v.detail,
                              sizeof v.detail)) {
      v.reason = bit(Reason::kGroundingMalformed);
      return v;
    }
    double uv[2][2];
    for (const vlm::VlmPoint& p : reply.points) {
      uv[p.role][0] = p.x;
      uv[p.role][1] = p.y;
    }
    if (g.num_points != 0) {
      for (int r = 0; r < 2; ++r) {
        if (out->mode != CoordMode::kNormalized1000 || std::fabs(out->uv[r][0] - uv[r][0]) > 1e-6 ||
            std::fabs(out->uv[r][1] - uv[r][1]) > 1e-6) {
          return refuse(Reason::kGroundingMalformed, "grounding's points disagree with its own VLM reply");
        }
      }
    }
    out->mode = CoordMode::kNormalized1000;
    for (int r = 0; r < 2; ++r) out->uv[r][0] = uv[r][0], out->uv[r][1] = uv[r][1];
  }
  if (!core::plausible_stamp(g.source_stamp_ns)) {
    return refuse(Reason::kGroundingMalformed,
                  "grounding has no plausible source image stamp (source_stamp_ns = %lld): it must name the VLM image "
                  "it answers",
                  static_cast<long long>(g.source_stamp_ns));
  }
  return {};
}

GroundingVerdict lift_grounding_point(const double uv_in[2], CoordMode mode, const char* role,
                                      std::int64_t source_stamp_ns, const std::uint16_t* depth_mm,
                                      const geometry::Calibration& calib, const geometry::RobustDepthParams& params,
                                      double p_base_m[3]) {
  const geometry::Intrinsics& k = calib.color;
  const double u = uv_in[0], v = uv_in[1];
  if (!std::isfinite(u) || !std::isfinite(v)) {
    return refuse(Reason::kGroundingMalformed, "grounding %s point is not finite", role);
  }
  Eigen::Vector2d uv(u, v);
  if (mode == CoordMode::kNormalized1000 &&
      geometry::normalized_to_pixel(u, v, k.width, k.height, &uv) != geometry::GeomStatus::kOk) {
    return refuse(Reason::kGroundingOutsideImage,
                  "grounding %s point (%.1f, %.1f) is outside the normalised range [0, 1000]", role, u, v);
  }
  const geometry::DepthImageView view{depth_mm, k.width, k.height, k.width, calib.depth_scale_m};
  geometry::LiftResult res;
  const geometry::GeomStatus st = geometry::lift(uv, view, k, calib.T_base_cam, params, &res);
  if (st != geometry::GeomStatus::kOk) {
    Reason reason = Reason::kGroundingMalformed;
    switch (st) {
      case geometry::GeomStatus::kOutsideImage:
      case geometry::GeomStatus::kWindowOutsideImage:
        reason = Reason::kGroundingOutsideImage;
        break;
      case geometry::GeomStatus::kNoValidDepth:
      case geometry::GeomStatus::kLowCoverage:
      case geometry::GeomStatus::kDepthOutOfRange:
        reason = Reason::kGroundingNoDepth;
        break;
      default:
        break;
    }
    return refuse(reason, "grounding %s pixel (%.1f, %.1f) of image %lld: %s (%d/%d valid depth pixels)", role, uv.x(),
                  uv.y(), static_cast<long long>(source_stamp_ns), geometry::to_string(st), res.depth.valid_count,
                  res.depth.window_count);
  }
  for (int i = 0; i < 3; ++i) p_base_m[i] = res.p_base_m[i];
  return {};
}

}  // namespace pointact::pipeline
