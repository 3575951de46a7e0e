#include "pointact/core/durable_file.h"

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cerrno>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <vector>

namespace pointact::core {

namespace {

std::string folder_of(const std::string& path) {
  const std::size_t slash = path.rfind('/');
  if (slash == std::string::npos) return ".";
  return slash == 0 ? "/" : path.substr(0, slash);
}

// The process's umask without changing it (umask(2) can only be read by setting it, which races with
// other threads creating files): Linux reports it in /proc/self/status; 022 if that is unavailable.
mode_t current_umask() {
  std::FILE* f = std::fopen("/proc/self/status", "r");
  unsigned mask = 022;
  if (f != nullptr) {
    char line[128];
    while (std::fgets(line, sizeof line, f) != nullptr) {
      if (std::sscanf(line, "Umask: %o", &mask) == 1) break;
    }
    std::fclose(f);
  }
  return static_cast<mode_t>(mask);
}

Status write_all(int fd, const void* data, std::size_t bytes, const std::string& what) {
  const char* p = static_cast<const char*>(data);
  while (bytes > 0) {
    const ssize_t n = ::write(fd, p, bytes);
    if (n < 0 && errno == EINTR) continue;
    if (n <= 0) {
      return Status::error(StatusCode::kIoError, "%s: write failed: %s", what.c_str(),
                           n < 0 ? std::strerror(errno) : "no progress");
    }
    p += n;
    bytes -= static_cast<std::size_t>(n);
  }
  return Status::ok();
}

Status fsync_folder(const std::string& path) {
  const std::string folder = folder_of(path);
  const int dfd = ::open(folder.c_str(), O_RDONLY | O_DIRECTORY | O_CLOEXEC);
  if (dfd < 0) {
    return Status::error(StatusCode::kIoError, "%s: cannot open its folder %s to sync it: %s", path.c_str(),
                         folder.c_str(), std::strerror(errno));
  }
  const int rc = ::fsync(dfd);
  const int err = errno;
  ::close(dfd);
  if (rc != 0) {
    return Status::error(StatusCode::kIoError, "%s: fsync of folder %s failed: %s", path.c_str(), folder.c_str(),
                         std::strerror(err));
  }
  return Status::ok();
}

}  // namespace

DurableFile::~DurableFile() { abandon(); }

void DurableFile::abandon() {
  if (fd_ >= 0) ::close(fd_);
  fd_ = -1;
  if (!tmp_.empty()) ::unlink(tmp_.c_str());
  tmp_.clear();
}

Status DurableFile::open(const std::string& path) {
  abandon();
  path_ = path;
  // A symlink is followed: the file it names is replaced, next to itself, and the link stays.
  struct stat target {};
  const bool exists = ::lstat(path.c_str(), &target) == 0;
  if (exists && S_ISLNK(target.st_mode)) {
    char* real = ::realpath(path.c_str(), nullptr);
    if (real == nullptr) {
      return Status::error(StatusCode::kIoError, "%s: a symlink whose target cannot be resolved: %s", path.c_str(),
                           std::strerror(errno));
    }
    path_ = real;
    std::free(real);
    if (::stat(path_.c_str(), &target) != 0) target = {};
  }
  if (exists && target.st_mode != 0 && !S_ISREG(target.st_mode)) {
    return Status::error(StatusCode::kInvalidArgument, "%s: not a regular file (a device, FIFO or folder)",
                         path.c_str());
  }
  std::vector<char> name(path_.begin(), path_.end());
  const char suffix[] = ".tmp.XXXXXX";
  name.insert(name.end(), suffix, suffix + sizeof suffix);  // with the terminating NUL
  fd_ = ::mkostemp(name.data(), O_CLOEXEC);
  if (fd_ < 0) {
    return Status::error(StatusCode::kIoError, "%s: cannot create a temporary file next to it: %s", path.c_str(),
                         std::strerror(errno));
  }
  tmp_ = name.data();
  // mkstemp creates 0600. A replaced file keeps its mode (and, for root, its owner); a new one gets what a
  // plain open() would give it.
  const bool replacing = target.st_mode != 0;
  const mode_t mode = replacing ? (target.st_mode & 07777) : (0666 & ~current_umask());
  if (::fchmod(fd_, mode) != 0 || (replacing && ::geteuid() == 0 && ::fchown(fd_, target.st_uid, target.st_gid) != 0)) {
    const int err = errno;
    abandon();
    return Status::error(StatusCode::kIoError, "%s: cannot set the mode or owner of its temporary: %s", path.c_str(),
                         std::strerror(err));
  }
  return Status::ok();
}

Status DurableFile::write(const void* data, std::size_t bytes) {
  if (fd_ < 0) return Status::error(StatusCode::kInternal, "%s: write before open", path_.c_str());
  Status st = write_all(fd_, data, bytes, path_);
  if (!st.is_ok()) abandon();
  return st;
}

Status DurableFile::commit() {
  if (fd_ < 0) return Status::error(StatusCode::kInternal, "%s: commit without an open file", path_.c_str());
  if (::fsync(fd_) != 0) {
    const int err = errno;
    abandon();
    return Status::error(StatusCode::kIoError, "%s: fsync failed: %s", path_.c_str(), std::strerror(err));
  }
  if (::close(fd_) != 0) {
    const int err = errno;
    fd_ = -1;
    abandon();
    return Status::error(StatusCode::kIoError, "%s: close failed: %s", path_.c_str(), std::strerror(err));
  }
  fd_ = -1;
  if (std::rename(tmp_.c_str(), path_.c_str()) != 0) {
    const int err = errno;
    abandon();
    return Status::error(StatusCode::kIoError, "%s: cannot replace it (rename): %s", path_.c_str(), std::strerror(err));
  }
  tmp_.clear();
  // The new content is in place even if this fails; the error says the folder entry may not be on disk.
  return fsync_folder(path_);
}

Status write_file_durably(const std::string& path, const std::string& bytes) {
  struct stat st {};
  if (::stat(path.c_str(), &st) == 0 && !S_ISREG(st.st_mode) && !S_ISDIR(st.st_mode)) {
    // A device or FIFO (--stats-json /dev/stdout, a pipe): nothing to replace, written as a stream.
    const int fd = ::open(path.c_str(), O_WRONLY | O_CLOEXEC);
    if (fd < 0) return Status::error(StatusCode::kIoError, "%s: cannot open: %s", path.c_str(), std::strerror(errno));
    Status written = write_all(fd, bytes.data(), bytes.size(), path);
    ::close(fd);
    return written;
  }
  DurableFile f;
  POINTACT_RETURN_IF_ERROR(f.open(path));
  POINTACT_RETURN_IF_ERROR(f.write(bytes.data(), bytes.size()));
  return f.commit();
}

Status append_line_durably(const std::string& path, const std::string& line) {
  const bool existed = ::access(path.c_str(), F_OK) == 0;
  const int fd = ::open(path.c_str(), O_WRONLY | O_APPEND | O_CREAT | O_CLOEXEC, 0666);
  if (fd < 0) return Status::error(StatusCode::kIoError, "%s: cannot open: %s", path.c_str(), std::strerror(errno));
  std::string text = line;
  text += '\n';
  struct stat before {};
  const bool sized = ::fstat(fd, &before) == 0;
  Status st = write_all(fd, text.data(), text.size(), path);
  // A partial line (disk full) would make the whole file unreadable: cut back to the last whole line.
  if (!st.is_ok() && sized) (void)::ftruncate(fd, before.st_size);
  if (st.is_ok() && ::fsync(fd) != 0) {
    st = Status::error(StatusCode::kIoError, "%s: fsync failed: %s", path.c_str(), std::strerror(errno));
  }
  if (::close(fd) != 0 && st.is_ok()) {
    st = Status::error(StatusCode::kIoError, "%s: close failed: %s", path.c_str(), std::strerror(errno));
  }
  if (st.is_ok() && !existed) st = fsync_folder(path);  // a new file's name must reach the disk too
  return st;
}

}  // namespace pointact::core
