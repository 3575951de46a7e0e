// The one whole-file reader of pointact (configs, profiles, CSVs, camera_info): the file's bytes, or an
// error that names the file and why it could not be read.
#pragma once

#include <string>

#include "pointact/core/status.h"

namespace pointact::core {

Status read_file(const std::string& path, std::string* out);

}  // namespace pointact::core
