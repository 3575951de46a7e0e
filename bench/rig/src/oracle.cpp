#include "pointact/rig/oracle.h"

#include <cstdio>
#include <opencv2/imgproc.hpp>

namespace pointact::rig {

bool oracle_target_pixel(const RgbdFrame& f, std::uint8_t id, PixelPoint* out) {
  cv::Mat mask(f.height, f.width, CV_8U);
  int count = 0;
  for (int i = 0; i < f.width * f.height; ++i) {
    const bool in = f.mask[static_cast<std::size_t>(i)] == id;
    mask.data[i] = in ? 255 : 0;
    count += in;
  }
  if (count == 0) return false;
  // Distance to the nearest non-object pixel; the image border counts as outside (padding).
  cv::Mat padded;
  cv::copyMakeBorder(mask, padded, 1, 1, 1, 1, cv::BORDER_CONSTANT, 0);
  cv::Mat dist;
  cv::distanceTransform(padded, dist, cv::DIST_L2, cv::DIST_MASK_PRECISE);
  cv::Point best;
  cv::minMaxLoc(dist, nullptr, nullptr, nullptr, &best);
  out->u = best.x - 1;
  out->v = best.y - 1;
  return true;
}

bool oracle_region_pixel(const Scene& s, const Body& region, PixelPoint* out) {
  const Eigen::Vector3d p = s.T_base_cam.inverse() * top_center(region);
  if (p.z() <= 0) return false;
  out->u = s.color.fx * p.x() / p.z() + s.color.ppx;
  out->v = s.color.fy * p.y() / p.z() + s.color.ppy;
  return out->u >= -0.5 && out->v >= -0.5 && out->u <= s.color.width - 0.5 && out->v <= s.color.height - 0.5;
}

double pixel_to_normalized(double px, int size) { return (px + 0.5) / size * 1000.0; }

std::string vlm_reply_text(vlm::ReplyFormat format, const PixelPoint& t, const std::string& tl, const PixelPoint& p,
                           const std::string& pl, int w, int h, double scale) {
  const double tx = scale * pixel_to_normalized(t.u, w), ty = scale * pixel_to_normalized(t.v, h);
  const double px = scale * pixel_to_normalized(p.u, w), py = scale * pixel_to_normalized(p.v, h);
  char buf[512];
  switch (format) {
    case vlm::ReplyFormat::kQwen3Vl:
      std::snprintf(buf, sizeof buf,
                    "```json\n[\n  {\"point_2d\": [%d, %d], \"label\": \"%s\", \"role\": \"target\"},\n"
                    "  {\"point_2d\": [%d, %d], \"label\": \"%s\", \"role\": \"placement\"}\n]\n```",
                    static_cast<int>(std::lround(tx)), static_cast<int>(std::lround(ty)), tl.c_str(),
                    static_cast<int>(std::lround(px)), static_cast<int>(std::lround(py)), pl.c_str());
      break;
    case vlm::ReplyFormat::kMolmo:  // percent with one decimal, as Molmo writes them
      std::snprintf(
          buf, sizeof buf,
          "<point x=\"%.1f\" y=\"%.1f\" alt=\"%s\">%s</point>\n<point x=\"%.1f\" y=\"%.1f\" alt=\"%s\">%s</point>",
          tx / 10, ty / 10, tl.c_str(), tl.c_str(), px / 10, py / 10, pl.c_str(), pl.c_str());
      break;
    case vlm::ReplyFormat::kGeminiEr:
      std::snprintf(
          buf, sizeof buf,
          "```json\n[\n  {\"point\": [%d, %d], \"label\": \"%s\"},\n  {\"point\": [%d, %d], \"label\": \"%s\"}\n]\n```",
          static_cast<int>(std::lround(ty)), static_cast<int>(std::lround(tx)), tl.c_str(),
          static_cast<int>(std::lround(py)), static_cast<int>(std::lround(px)), pl.c_str());
      break;
  }
  return buf;
}

VlmOutcome realistic_vlm(const VlmRealism& r, std::mt19937_64* rng, PixelPoint* t, PixelPoint* p) {
  std::uniform_real_distribution<double> uni(0, 1);
  std::normal_distribution<double> g(0, 1);
  const double x = uni(*rng);
  if (x < r.missing_probability) return VlmOutcome::kMissing;
  if (x < r.missing_probability + r.malformed_probability) return VlmOutcome::kMalformed;
  t->u += r.pixel_noise_px * g(*rng);
  t->v += r.pixel_noise_px * g(*rng);
  p->u += r.pixel_noise_px * g(*rng);
  p->v += r.pixel_noise_px * g(*rng);
  return VlmOutcome::kGood;
}

}  // namespace pointact::rig
