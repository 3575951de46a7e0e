#include "report_io.h"

#include <cstdio>

#include "pointact/core/file_io.h"

namespace pointact::bench {
namespace {

bool write_file(const std::string& path, const std::string& text) { return core::write_text_file(path, text).is_ok(); }

}  // namespace

bool write_reports(const char* command, const Options& o, const std::string& json, const std::string& markdown) {
  if (o.json_path.empty()) {
    std::fputs(json.c_str(), stdout);
  } else if (!write_file(o.json_path, json)) {
    std::fprintf(stderr, "pointact-bench %s: cannot write %s\n", command, o.json_path.c_str());
    return false;
  }
  if (!o.markdown_path.empty() && !write_file(o.markdown_path, markdown)) {
    std::fprintf(stderr, "pointact-bench %s: cannot write %s\n", command, o.markdown_path.c_str());
    return false;
  }
  std::fputs(markdown.c_str(), stderr);
  return true;
}

}  // namespace pointact::bench
