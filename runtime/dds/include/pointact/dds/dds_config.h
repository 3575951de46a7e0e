// The `dds:` section every pointact config shares (pointactd, pointact-arm, pointact-vlm): domain,
// profile and DDS Security, read the same way everywhere. Each caller reads its own extra keys.
#pragma once

#include <string>

#include "pointact/config/yaml_reader.h"
#include "pointact/dds/participant.h"

namespace pointact::dds {

/// Reads `domain`, `profile` and `security: {dir, role}` of mapping `m` (the config's `dds:`); relative
/// paths are against `base_dir`. Throws config::YamlError naming the field, as MapReader does.
void read_dds_section(config::MapReader& m, const std::string& base_dir, DdsSettings* out);

}  // namespace pointact::dds
