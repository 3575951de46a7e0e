// The fuzz input as a file (readers that take a path: safetensors, PNG): an in-memory file and its
// /proc/self/fd path, closed with the object.
#pragma once

#include <sys/mman.h>
#include <unistd.h>

#include <cstddef>
#include <cstdint>
#include <string>

namespace pointact::fuzz {

struct MemfdInput {
  int fd = -1;
  std::string path;
  MemfdInput(const std::uint8_t* data, std::size_t size) {
    fd = memfd_create("fuzz-input", 0);
    if (fd < 0) return;
    if (size > 0 && write(fd, data, size) != static_cast<ssize_t>(size)) {
      close(fd);
      fd = -1;
      return;
    }
    path = "/proc/self/fd/" + std::to_string(fd);
  }
  ~MemfdInput() {
    if (fd >= 0) close(fd);
  }
  MemfdInput(const MemfdInput&) = delete;
  MemfdInput& operator=(const MemfdInput&) = delete;
  bool ok() const { return fd >= 0; }
};

}  // namespace pointact::fuzz
