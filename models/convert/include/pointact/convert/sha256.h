// SHA-256, to record in a device model which checkpoint it was converted from.
#pragma once

#include <cstddef>
#include <cstdint>
#include <string>

namespace pointact::convert {

class Sha256 {
 public:
  Sha256();
  void update(const void* data, std::size_t bytes);
  std::string hex_digest();  ///< finishes; lower-case hex

 private:
  void block(const unsigned char* p);
  std::uint32_t h_[8];
  unsigned char buf_[64];
  std::size_t buf_len_ = 0;
  std::uint64_t total_ = 0;
};

}  // namespace pointact::convert
