// A VLM's raw answer to the grounding prompt, in one of the formats of reply_format.h, parsed strictly
// and without allocation into two points in [0, 1000] (x, y) with their roles. Tolerates only what VLMs
// really add: a ```json fence and whitespace (JSON formats), whitespace (Molmo).
#pragma once

#include <cstddef>

#include "pointact/vlm/reply_format.h"

namespace pointact::vlm {

struct VlmPoint {
  double x = 0, y = 0;  ///< normalised [0, 1000] (range not checked here)
  char label[64] = {};
  int role = -1;  ///< 0 target, 1 placement
};

struct VlmReply {
  VlmPoint points[2];
  int count = 0;
};

/// False with a short reason in error[0, error_capacity) when the text is not exactly one target and one
/// placement in `format`.
bool parse_vlm_reply(ReplyFormat format, const char* text, std::size_t length, VlmReply* out, char* error,
                     std::size_t error_capacity);

}  // namespace pointact::vlm
