#include "pointact/safety/envelope_config.h"

#include <vector>

namespace pointact::safety {

void read_envelope(config::MapReader& m, Envelope* e) {
  const struct {
    const char* key;
    double* dst;
  } boxes[] = {{"workspace_min_m", e->workspace_min_m}, {"workspace_max_m", e->workspace_max_m}};
  for (const auto& b : boxes) {
    if (!m.has(b.key)) continue;
    const std::vector<double> v = m.numbers(b.key, 3);
    for (int i = 0; i < 3; ++i) b.dst[i] = v[static_cast<std::size_t>(i)];
  }
  for (int i = 0; i < 3; ++i) {
    if (!(e->workspace_min_m[i] < e->workspace_max_m[i])) {
      m.fail("workspace_max_m", "must exceed workspace_min_m on every axis");
    }
  }
  if (m.has("max_step_translation_m")) e->max_step_translation_m = m.positive("max_step_translation_m");
  if (m.has("max_step_rotation_rad")) e->max_step_rotation_rad = m.positive("max_step_rotation_rad");
  if (m.has("max_speed_mps")) e->max_speed_mps = m.positive("max_speed_mps");
  if (m.has("max_rot_speed_radps")) e->max_rot_speed_radps = m.positive("max_rot_speed_radps");
  if (m.has("gripper_min_m")) e->gripper_min_m = m.number("gripper_min_m");
  if (m.has("gripper_max_m")) e->gripper_max_m = m.positive("gripper_max_m");
  if (!(e->gripper_min_m < e->gripper_max_m)) m.fail("gripper_max_m", "must exceed gripper_min_m");
}

}  // namespace pointact::safety
