// The VLM reply parser pointactd runs at its trust boundary: every format, any bytes.
#include <cstddef>
#include <cstdint>
#include <cstring>

#include "pointact/vlm/vlm_reply.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  if (size == 0) return 0;
  using namespace pointact::vlm;
  const auto format = static_cast<ReplyFormat>(data[0] % (kNumReplyFormats + 1));  // one beyond: unknown
  VlmReply reply;
  char error[160];
  const bool ok =
      parse_vlm_reply(format, reinterpret_cast<const char*>(data + 1), size - 1, &reply, error, sizeof error);
  if (ok && (reply.count != 2 || reply.points[0].role == reply.points[1].role)) __builtin_trap();
  if (!ok && std::memchr(error, '\0', sizeof error) == nullptr) __builtin_trap();  // always terminated
  return 0;
}
