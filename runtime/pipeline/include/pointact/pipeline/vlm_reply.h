// The VLM's raw answer to the paper's grounding prompt (method.md §1): a JSON array of two objects
// {"point_2d": [x, y], "label": "...", "role": "target"|"placement"}, coordinates in [0, 1000]. Parsed
// strictly, without allocation, tolerating only what VLMs really add: a ```json fence and whitespace.
#pragma once

#include <cstddef>

namespace pointact::pipeline {

struct VlmPoint {
  double x = 0, y = 0;  ///< normalised [0, 1000] as the VLM wrote them (range not checked here)
  char label[64] = {};
  int role = -1;  ///< 0 target, 1 placement
};

struct VlmReply {
  VlmPoint points[2];
  int count = 0;
};

/// False with a short reason in error[0, error_capacity) when the text is not exactly such an array
/// with one target and one placement.
bool parse_vlm_reply(const char* text, std::size_t length, VlmReply* out, char* error, std::size_t error_capacity);

}  // namespace pointact::pipeline
