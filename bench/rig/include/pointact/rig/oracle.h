// The paper's oracle grounding (method.md §1, issue 6): the target is the innermost pixel of its
// instance mask (distance transform), a placement region is its 3D top centre projected into the image
// (pointactd re-lifts it through depth). Answers in any of the VLM point formats, with pixel noise and
// latency in "realistic" mode (broken replies are the stand-in server's faults).
#pragma once

#include <cstdint>
#include <random>
#include <string>

#include "pointact/rig/renderer.h"
#include "pointact/rig/scene.h"
#include "pointact/vlm/reply_format.h"

namespace pointact::rig {

struct PixelPoint {
  double u = 0, v = 0;  ///< continuous pixel coordinates (centres at integers)
};

/// Innermost pixel of the pixels whose mask equals `instance_id`. False if none is visible.
bool oracle_target_pixel(const RgbdFrame& frame, std::uint8_t instance_id, PixelPoint* out);
/// Projection of the region's top centre. False if it falls outside the image or behind the camera.
bool oracle_region_pixel(const Scene& scene, const Body& region, PixelPoint* out);

/// Pixel → the VLM's normalised coordinate (inverse of pointact's normalized_to_pixel).
double pixel_to_normalized(double px, int size);

/// The reply text a VLM answering the grounding prompt writes, in `format` (Qwen3-VL JSON, Molmo <point> markup in
/// percent, Gemini Robotics-ER JSON with [y, x]); coordinates multiplied by `coord_scale` (a VLM answering for another
/// image size).
std::string vlm_reply_text(vlm::ReplyFormat format, const PixelPoint& target, const std::string& target_label,
                           const PixelPoint& placement, const std::string& placement_label, int width, int height,
                           double coord_scale = 1.0);

struct VlmRealism {
  double pixel_noise_px = 0;  ///< Gaussian σ added to both points
  double latency_s = 0.3;     ///< reply delay after the image
  double malformed_probability = 0;
  double missing_probability = 0;
};

enum class VlmOutcome { kGood, kMalformed, kMissing };

/// Draws the outcome of one VLM call and perturbs the points (deterministic for the generator's state).
VlmOutcome realistic_vlm(const VlmRealism& r, std::mt19937_64* rng, PixelPoint* target, PixelPoint* placement);

}  // namespace pointact::rig
