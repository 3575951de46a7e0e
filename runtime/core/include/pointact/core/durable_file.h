// Durable file replacement for everything pointact saves (calibration, device models, reports, captures):
// written under a unique temporary name in the same folder, fsynced, renamed over the target and the
// folder fsynced, so a crash or a power cut leaves the old file or the new one, never a mix.
#pragma once

#include <cstddef>
#include <string>

#include "pointact/core/status.h"

namespace pointact::core {

/// One replacement in progress. Nothing reaches `path` until commit(); destroying an uncommitted
/// DurableFile (an error, an exception, an early return) removes the temporary and leaves `path` as it was.
class DurableFile {
 public:
  DurableFile() = default;
  ~DurableFile();
  DurableFile(const DurableFile&) = delete;
  DurableFile& operator=(const DurableFile&) = delete;

  /// Creates the temporary next to `path` (mkstemp: "<path>.tmp.XXXXXX"). A symlink is followed (the
  /// file it names is replaced, the link stays); an existing file keeps its mode; a target that is not
  /// a regular file is an error.
  Status open(const std::string& path);
  Status write(const void* data, std::size_t bytes);
  /// fsync, close, rename over the target, fsync the folder. The error names the file and the step.
  Status commit();
  /// Removes the temporary without touching the target (also what the destructor does).
  void abandon();
  const std::string& temp_path() const { return tmp_; }

 private:
  int fd_ = -1;
  std::string path_, tmp_;
};

/// Replaces `path` with `bytes` durably (DurableFile in one call). A device or FIFO (/dev/stdout, a
/// pipe) is written as a stream instead: there is nothing to replace.
Status write_file_durably(const std::string& path, const std::string& bytes);

/// Appends `line` (a newline is added) to `path`, creating it, and fsyncs before returning: a log of
/// samples that survives an interruption sample by sample.
Status append_line_durably(const std::string& path, const std::string& line);

}  // namespace pointact::core
