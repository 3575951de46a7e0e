#include "pointact/vlm/reply_format.h"

namespace pointact::vlm {

const char* reply_format_name(ReplyFormat f) {
  switch (f) {
    case ReplyFormat::kQwen3Vl:
      return "qwen3vl";
    case ReplyFormat::kMolmo:
      return "molmo";
    case ReplyFormat::kGeminiEr:
      return "gemini_er";
  }
  return "unknown";
}

bool reply_format_from_name(const std::string& name, ReplyFormat* out) {
  for (int i = 0; i < kNumReplyFormats; ++i) {
    const auto f = static_cast<ReplyFormat>(i);
    if (name == reply_format_name(f)) {
      *out = f;
      return true;
    }
  }
  return false;
}

const char* default_prompt(ReplyFormat f) {
  switch (f) {
    case ReplyFormat::kQwen3Vl:  // method.md §1, verbatim from the paper's appendix
      return "Task: \"{task}\"\n"
             "\n"
             "Based on this task, look at the image and identify:\n"
             "\n"
             "1. The object that needs to be picked up (role: \"target\")\n"
             "2. The location or object where it should be placed (role: \"placement\")\n"
             "\n"
             "Output ONLY a JSON array with exactly two entries, no extra text:\n"
             "\n"
             "[\n"
             "  {\"point_2d\": [x, y], \"label\": \"<object name>\", \"role\": \"target\"},\n"
             "  {\"point_2d\": [x, y], \"label\": \"<object name>\", \"role\": \"placement\"}\n"
             "]";
    case ReplyFormat::kMolmo:  // Molmo points in its own markup; the order carries the role
      return "Task: \"{task}\"\n"
             "Point first to the object that needs to be picked up, then to the location or object where it "
             "should be placed. Answer with exactly two points.";
    case ReplyFormat::kGeminiEr:  // Gemini Robotics-ER's documented pointing answer; the order carries the role
      return "Task: \"{task}\"\n"
             "Point to two things: first the object that needs to be picked up, then the location or object "
             "where it should be placed. The answer should follow the json format: "
             "[{\"point\": <point>, \"label\": <label1>}, ...]. The points are in [y, x] format normalized to "
             "0-1000.";
  }
  return "";
}

std::string fill_prompt(const std::string& prompt, const std::string& task) {
  std::string out;
  std::size_t pos = 0;
  for (;;) {
    const std::size_t at = prompt.find("{task}", pos);
    if (at == std::string::npos) break;
    out.append(prompt, pos, at - pos);
    out += task;
    pos = at + 6;
  }
  out.append(prompt, pos, std::string::npos);
  return out;
}

}  // namespace pointact::vlm
