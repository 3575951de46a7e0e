#include "pointact/core/file_io.h"

#include <cerrno>
#include <cstring>
#include <fstream>
#include <sstream>

#include "pointact/core/durable_file.h"

namespace pointact::core {

Status read_file(const std::string& path, std::string* out) {
  std::ifstream in(path, std::ios::binary);
  if (!in) return Status::error(StatusCode::kNotFound, "%s: cannot open: %s", path.c_str(), std::strerror(errno));
  std::ostringstream text;
  text << in.rdbuf();
  if (in.bad()) return Status::error(StatusCode::kIoError, "%s: read error", path.c_str());
  *out = text.str();
  return Status::ok();
}

Status write_text_file(const std::string& path, const std::string& text) { return write_file_durably(path, text); }

}  // namespace pointact::core
