// Where a VLM grounding is judged: the structure check (episode, image size, point count, roles, or the
// VLM's raw reply parsed strictly) as a pure function, and the lift of each point through the depth
// frame of the grounding's source image into the base frame. The pipeline holds the result; this file
// decides whether there is one.
#pragma once

#include <cstddef>
#include <cstdint>

#include "pointact/geometry/calibration_file.h"
#include "pointact/geometry/robust_depth.h"
#include "pointact/pipeline/tick_types.h"

namespace pointact::pipeline {

/// The two points of a structurally valid grounding, indexed by PointRole, in `mode` coordinates.
struct GroundingPixels {
  double uv[2][2] = {};  ///< [role][u, v]
  CoordMode mode = CoordMode::kPixels;
};

/// Why a grounding is refused, and in words.
struct GroundingVerdict {
  ReasonSet reason = 0;  ///< 0: accepted; else one of the kGrounding* reasons
  char detail[kDetailCapacity] = {};
};

/// Checks `g` against the current episode (`have_episode`: an instruction was seen) and the camera size.
/// Never allocates. On acceptance fills *out.
GroundingVerdict validate_grounding(const Grounding& g, bool have_episode, std::uint64_t episode_id, int image_width,
                                    int image_height, GroundingPixels* out);

/// Lifts one point (role names it in the message) through `depth_mm` (the calibration's colour size,
/// aligned to colour) into *p_base_m. Pixels outside the image, no valid depth, a non-finite point:
/// a verdict with the matching reason.
GroundingVerdict lift_grounding_point(const double uv[2], CoordMode mode, const char* role,
                                      std::int64_t source_stamp_ns, const std::uint16_t* depth_mm,
                                      const geometry::Calibration& calibration,
                                      const geometry::RobustDepthParams& params, double p_base_m[3]);

}  // namespace pointact::pipeline
