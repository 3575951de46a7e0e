#include "pointact/vlm/chat_request.h"

#include <nlohmann/json.hpp>

#include "pointact/core/json_read.h"

namespace pointact::vlm {

std::string make_chat_request(const std::string& model, const std::string& prompt, const std::string& jpeg_base64,
                              int max_tokens) {
  nlohmann::json image_part = {{"type", "image_url"},
                               {"image_url", {{"url", "data:image/jpeg;base64," + jpeg_base64}}}};
  nlohmann::json text_part = {{"type", "text"}, {"text", prompt}};
  nlohmann::json body = {
      {"model", model},
      {"temperature", 0},
      {"max_tokens", max_tokens},
      {"stream", false},
      {"messages", nlohmann::json::array({{{"role", "user"}, {"content", {image_part, text_part}}}})}};
  return body.dump();
}

Status parse_chat_response(const std::string& body, ChatAnswer* out) {
  core::Json j;  // the project's one JSON reader: a repeated key or a NUL is refused here too
  if (const Status st = core::parse_json(body, "the server's answer", &j); !st.is_ok()) return st;
  if (!j.is_object()) return Status::error(StatusCode::kFormat, "the server's answer is not a JSON object");
  if (j.contains("model") && j["model"].is_string()) out->model = j["model"].get<std::string>();
  if (!j.contains("choices") || !j["choices"].is_array() || j["choices"].empty()) {
    return Status::error(StatusCode::kFormat, "the server's answer has no choices");
  }
  const core::Json& choice = j["choices"][0];
  if (!choice.is_object() || !choice.contains("message") || !choice["message"].is_object()) {
    return Status::error(StatusCode::kFormat, "choices[0] has no message");
  }
  const core::Json& content = choice["message"].value("content", core::Json());
  out->content.clear();
  if (content.is_string()) {
    out->content = content.get<std::string>();
  } else if (content.is_array()) {  // some servers answer with content parts
    for (const core::Json& part : content) {
      if (part.is_object() && part.value("type", "") == "text" && part.contains("text") && part["text"].is_string()) {
        out->content += part["text"].get<std::string>();
      }
    }
  } else {
    return Status::error(StatusCode::kFormat, "choices[0].message.content is neither text nor text parts");
  }
  if (out->content.empty()) return Status::error(StatusCode::kFormat, "the answer's content is empty");
  return Status::ok();
}

}  // namespace pointact::vlm
