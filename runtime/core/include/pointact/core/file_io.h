// The one whole-file reader of pointact (configs, profiles, CSVs, camera_info): the file's bytes, or an
// error that names the file and why it could not be read; and the writer of small text reports.
#pragma once

#include <string>

#include "pointact/core/status.h"

namespace pointact::core {

Status read_file(const std::string& path, std::string* out);
/// Replaces `path` with `text` (a report, a stats file) durably (durable_file.h); the error names the
/// file and why.
Status write_text_file(const std::string& path, const std::string& text);

}  // namespace pointact::core
