#include "pointact/sensors/replay_folder.h"

#include <sys/stat.h>

#include <charconv>
#include <fstream>
#include <sstream>

namespace pointact::sensors {

namespace {
bool is_file(const std::string& p) {
  struct stat st {};
  return ::stat(p.c_str(), &st) == 0 && S_ISREG(st.st_mode);
}
}  // namespace

namespace {
std::string read_index(const std::string& folder, std::vector<ReplayFrame>* frames) {
  frames->clear();
  const std::string index = folder + "/frames.csv";
  std::ifstream in(index);
  if (!in) return index + ": cannot open (a replay folder needs frames.csv, see README 'Replay folder')";
  std::string line;
  int line_no = 0;
  if (!std::getline(in, line) || (++line_no, line != "stamp_ns,depth,color")) {
    return index + ":1: expected the header 'stamp_ns,depth,color'";
  }
  while (std::getline(in, line)) {
    ++line_no;
    if (line.empty()) continue;
    const std::string where = index + ":" + std::to_string(line_no) + ": ";
    const auto c1 = line.find(','), c2 = line.find(',', c1 == std::string::npos ? c1 : c1 + 1);
    if (c1 == std::string::npos || c2 == std::string::npos || line.find(',', c2 + 1) != std::string::npos) {
      return where + "expected 'stamp_ns,depth,color', found '" + line + "'";
    }
    ReplayFrame f;
    const auto r = std::from_chars(line.data(), line.data() + c1, f.stamp_ns);
    if (r.ec != std::errc() || r.ptr != line.data() + c1 || f.stamp_ns <= 0) {
      return where + "stamp_ns: expected a positive integer (ns), found '" + line.substr(0, c1) + "'";
    }
    if (!frames->empty() && f.stamp_ns <= frames->back().stamp_ns) {
      return where + "stamp_ns must increase strictly (" + std::to_string(f.stamp_ns) + " after " +
             std::to_string(frames->back().stamp_ns) + ")";
    }
    f.depth_path = folder + "/" + line.substr(c1 + 1, c2 - c1 - 1);
    f.color_path = folder + "/" + line.substr(c2 + 1);
    if (!is_file(f.depth_path)) return where + "depth file '" + f.depth_path + "' does not exist";
    if (!is_file(f.color_path)) return where + "color file '" + f.color_path + "' does not exist";
    frames->push_back(std::move(f));
  }
  if (frames->empty()) return index + ": no frames";
  return "";
}
}  // namespace

Status read_replay_index(const std::string& folder, std::vector<ReplayFrame>* frames) {
  const std::string e = read_index(folder, frames);
  return e.empty() ? Status::ok() : Status::error(StatusCode::kFormat, "%s", e.c_str());
}

Status write_replay_index(const std::string& folder, const std::vector<ReplayFrame>& frames) {
  const std::string index = folder + "/frames.csv";
  std::ofstream out(index);
  if (!out) return Status::error(StatusCode::kIoError, "%s: cannot create", index.c_str());
  out << "stamp_ns,depth,color\n";
  for (const ReplayFrame& f : frames) out << f.stamp_ns << ',' << f.depth_path << ',' << f.color_path << '\n';
  return out.good() ? Status::ok() : Status::error(StatusCode::kIoError, "%s: write failed", index.c_str());
}

}  // namespace pointact::sensors
