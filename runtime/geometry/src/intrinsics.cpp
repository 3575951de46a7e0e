#include "pointact/geometry/intrinsics.h"

#include <cmath>

namespace pointact::geometry {

namespace {
struct NamedModel {
  DistortionModel model;
  const char* name;
};
constexpr NamedModel kModels[] = {
    {DistortionModel::kNone, "none"},
    {DistortionModel::kModifiedBrownConrady, "modified_brown_conrady"},
    {DistortionModel::kInverseBrownConrady, "inverse_brown_conrady"},
    {DistortionModel::kFTheta, "ftheta"},
    {DistortionModel::kBrownConrady, "brown_conrady"},
    {DistortionModel::kKannalaBrandt4, "kannala_brandt4"},
};
}  // namespace

const char* model_name(DistortionModel model) {
  for (const auto& m : kModels) {
    if (m.model == model) return m.name;
  }
  return "invalid";
}

std::optional<DistortionModel> model_from_name(std::string_view name) {
  for (const auto& m : kModels) {
    if (name == m.name) return m.model;
  }
  return std::nullopt;
}

GeomStatus validate_intrinsics(const Intrinsics& k) {
  if (!std::isfinite(k.fx) || !std::isfinite(k.fy) || !std::isfinite(k.ppx) || !std::isfinite(k.ppy)) {
    return GeomStatus::kInvalidIntrinsics;
  }
  for (double c : k.coeffs) {
    if (!std::isfinite(c)) return GeomStatus::kInvalidIntrinsics;
  }
  if (k.width <= 0 || k.height <= 0 || !(k.fx > 0) || !(k.fy > 0)) return GeomStatus::kInvalidIntrinsics;
  if (std::string_view(model_name(k.model)) == "invalid") return GeomStatus::kInvalidIntrinsics;
  if (k.model == DistortionModel::kFTheta && !(k.coeffs[0] > 0)) return GeomStatus::kInvalidIntrinsics;
  return GeomStatus::kOk;
}

}  // namespace pointact::geometry
