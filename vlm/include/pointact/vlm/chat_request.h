// The OpenAI-compatible chat-completions exchange (vLLM, SGLang, llama.cpp's server): the request the
// bridge sends (one user message: the prompt and the JPEG as a base64 data URL, temperature 0, a
// max-tokens bound) and the answer's text, both through nlohmann-json.
#pragma once

#include <string>

#include "pointact/core/status.h"

namespace pointact::vlm {

std::string make_chat_request(const std::string& model, const std::string& prompt, const std::string& jpeg_base64,
                              int max_tokens);

struct ChatAnswer {
  std::string content;  ///< choices[0].message.content (text parts joined)
  std::string model;    ///< the "model" the server says answered ("" if absent)
};

/// kFormat naming what is missing when `body` is not a chat-completion response with text content.
Status parse_chat_response(const std::string& body, ChatAnswer* out);

}  // namespace pointact::vlm
