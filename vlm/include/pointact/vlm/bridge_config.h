// pointact-vlm's configuration file (YAML; every key documented in vlm/pointact-vlm.yaml, unknown keys
// are errors): the VLM server, the point format and prompt, retries, when to ask again, DDS.
#pragma once

#include <cstdint>
#include <string>

#include "pointact/core/status.h"
#include "pointact/dds/participant.h"
#include "pointact/vlm/reply_format.h"
#include "pointact/vlm/retry_policy.h"

namespace pointact::vlm {

struct BridgeConfig {
  std::string url = "http://127.0.0.1:8000/v1/chat/completions";
  std::string model = "Qwen/Qwen3-VL-4B-Instruct";
  std::string api_key_env;   ///< name of an environment variable holding the key ("" = none)
  std::string api_key_file;  ///< or a file holding it (first line)
  long connect_timeout_ms = 2000;
  long timeout_ms = 30000;
  int max_tokens = 256;
  bool verify_tls = true;
  std::string ca_file;
  RetryPolicy retry;
  ReplyFormat format = ReplyFormat::kQwen3Vl;
  std::string prompt;                                 ///< with {task}; "" = the format's default
  std::int64_t reground_interval_ns = 2'000'000'000;  ///< pointactd asking again: at most this often
  std::int64_t slow_ns = 5'000'000'000;               ///< a grounding slower than this sets health "slow"
  double health_rate_hz = 2;
  dds::DdsSettings dds;
};

/// Reads and validates `path` ("file:line: field 'a.b': ..." on errors).
Status load_bridge_config(const std::string& path, BridgeConfig* out);
Status parse_bridge_config(const std::string& text, const std::string& file, BridgeConfig* out);
/// The API key from the configured variable or file ("" when neither is configured). A configured
/// variable that is unset or empty, or a file that cannot be read or is empty, is an error naming it
/// (never the key).
Status read_api_key(const BridgeConfig& c, std::string* key);
/// The server's model list next to the chat endpoint (…/chat/completions → …/models), for --check.
std::string models_url(const std::string& chat_url);

}  // namespace pointact::vlm
