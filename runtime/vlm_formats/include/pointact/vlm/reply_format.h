// The point formats VLMs answer a grounding prompt in, and each one's default prompt. The bridge
// (pointact-vlm) picks one in its config and says which in every Grounding; pointactd parses the reply
// with the same code (runtime/vlm_formats/src/vlm_reply.cpp), since it is the trust boundary.
#pragma once

#include <cstdint>
#include <string>

namespace pointact::vlm {

enum class ReplyFormat : std::uint8_t {
  kQwen3Vl = 0,   ///< [{"point_2d": [x, y], "label": …, "role": "target"|"placement"}], [0, 1000]
  kMolmo = 1,     ///< <point x="…" y="…" alt="…">…</point> twice (or one <points x1 y1 x2 y2>), percent
  kGeminiEr = 2,  ///< [{"point": [y, x], "label": …}] twice, [0, 1000], y first; first = target
};
inline constexpr int kNumReplyFormats = 3;

/// "qwen3vl", "molmo", "gemini_er".
const char* reply_format_name(ReplyFormat f);
/// The format named `name`; false if there is none.
bool reply_format_from_name(const std::string& name, ReplyFormat* out);
/// The default prompt of a format with "{task}" where the instruction goes (Qwen3-VL: the paper's, verbatim).
const char* default_prompt(ReplyFormat f);
/// `prompt` with every "{task}" replaced by `task`.
std::string fill_prompt(const std::string& prompt, const std::string& task);

}  // namespace pointact::vlm
