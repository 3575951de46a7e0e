// Headless RGB-D rendering of the rig's scene: a surfaceless EGL context (Mesa's llvmpipe without a
// GPU; whatever device the EGL platform offers with one) and OpenGL ES 3 into an offscreen framebuffer.
// One pass writes colour (Lambert), camera-frame Z in micrometres and the instance id, so depth and
// mask are exact per pixel centre, not recovered from a non-linear depth buffer.
#pragma once

#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "pointact/rig/scene.h"

namespace pointact::rig {

struct RgbdFrame {
  int width = 0, height = 0;
  std::vector<std::uint8_t> rgb;        ///< RGB8, row-major, top row first
  std::vector<std::uint16_t> depth_mm;  ///< z16, depth scale 0.001 m, aligned to colour; 0 = no surface
  std::vector<std::uint8_t> mask;       ///< instance id per pixel (Body::instance_id; 0 = table/background)
};

class Renderer {
 public:
  /// Creates the EGL context and framebuffer for width × height. Null with *error on failure.
  static std::unique_ptr<Renderer> create(int width, int height, std::string* error);
  ~Renderer();
  Renderer(const Renderer&) = delete;
  Renderer& operator=(const Renderer&) = delete;

  /// Renders `scene` from its camera. False with *error on a GL error.
  bool render(const Scene& scene, RgbdFrame* out, std::string* error);
  /// GL_RENDERER and the EGL platform used, for reports ("llvmpipe (LLVM 15, 256 bits), surfaceless").
  const std::string& description() const { return description_; }

  struct Gl;

 private:
  Renderer() = default;
  std::unique_ptr<Gl> gl_;
  std::string description_;
};

struct DepthNoise {
  double subpixel = 0.08;     ///< s of the RMS formula (camera.md §3)
  double focal_px = 384.207;  ///< depth-stream focal length (D435 depth 640 × 480)
  double baseline_mm = 50.0;
  double hole_fraction = 0.0;  ///< random pixels set to 0 (no data)
  bool edge_holes = false;     ///< also drop pixels at depth discontinuities (> 2 cm jump)
};

/// RMS depth error (mm) at depth z (mm): z² · s / (f · B).
double depth_noise_rms_mm(const DepthNoise& n, double z_mm);

/// D435-style noise in place: Gaussian with the formula's RMS, then holes. Deterministic for `seed`.
void apply_depth_noise(const DepthNoise& n, std::uint64_t seed, RgbdFrame* frame);

}  // namespace pointact::rig
