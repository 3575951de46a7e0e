#include "pointact/vlm/bridge_config.h"

#include <algorithm>
#include <cstdlib>

#include "pointact/config/yaml_reader.h"
#include "pointact/core/file_io.h"
#include "pointact/dds/dds_config.h"

namespace pointact::vlm {

namespace {}  // namespace

Status parse_bridge_config(const std::string& text, const std::string& file, BridgeConfig* c) {
  using config::MapReader;
  const std::size_t slash = file.rfind('/');
  const std::string base = slash == std::string::npos ? "" : file.substr(0, slash);
  auto resolve = [&base](const std::string& p) {
    return p.empty() || p[0] == '/' || base.empty() ? p : base + "/" + p;
  };
  try {
    MapReader root(config::parse_yaml(text, file), "", file);
    {
      MapReader m = root.map("server");
      c->url = m.string("url");
      if (c->url.rfind("http://", 0) != 0 && c->url.rfind("https://", 0) != 0) {
        m.fail("url", "must start with http:// or https://, found '" + c->url + "'");
      }
      c->model = m.string("model");
      if (m.has("api_key_env")) c->api_key_env = m.string("api_key_env");
      if (m.has("api_key_file")) c->api_key_file = resolve(m.string("api_key_file"));
      if (!c->api_key_env.empty() && !c->api_key_file.empty()) {
        m.fail("api_key_file", "give api_key_env or api_key_file, not both");
      }
      if (m.has("connect_timeout_ms")) c->connect_timeout_ms = m.integer("connect_timeout_ms", 1, 600000);
      if (m.has("timeout_ms")) c->timeout_ms = m.integer("timeout_ms", 1, 3600000);
      if (m.has("max_tokens")) c->max_tokens = m.integer("max_tokens", 16, 32768);
      if (m.has("tls_verify")) c->verify_tls = m.boolean("tls_verify");
      if (m.has("ca_file")) c->ca_file = resolve(m.string("ca_file"));
      m.finish();
    }
    if (root.has("retry")) {
      MapReader m = root.map("retry");
      if (m.has("max_attempts")) c->retry.max_attempts = m.integer("max_attempts", 1, 20);
      if (m.has("initial_backoff_ms")) c->retry.initial_backoff_ns = m.duration_ms("initial_backoff_ms", 1, 600'000);
      if (m.has("max_backoff_ms")) c->retry.max_backoff_ns = m.duration_ms("max_backoff_ms", 1, 3'600'000);
      if (c->retry.max_backoff_ns < c->retry.initial_backoff_ns)
        m.fail("max_backoff_ms", "must be >= initial_backoff_ms");
      m.finish();
    }
    if (root.has("format")) {
      MapReader m = root.map("format");
      if (m.has("name")) {
        const std::string name = m.choice("name", {"qwen3vl", "molmo", "gemini_er"});
        reply_format_from_name(name, &c->format);
      }
      if (m.has("prompt")) {
        c->prompt = m.string("prompt");  // "" = the format's default
        if (!c->prompt.empty() && c->prompt.find("{task}") == std::string::npos)
          m.fail("prompt", "must contain {task}");
      }
      m.finish();
    }
    if (root.has("grounding")) {
      MapReader m = root.map("grounding");
      if (m.has("reground_interval_ms")) c->reground_interval_ns = m.duration_ms("reground_interval_ms", 1, 3'600'000);
      if (m.has("slow_ms")) c->slow_ns = m.duration_ms("slow_ms", 1, 600'000);
      m.finish();
    }
    if (root.has("dds")) {
      MapReader m = root.map("dds");
      dds::read_dds_section(m, base, &c->dds);
      m.finish();
    }
    if (root.has("health")) {
      MapReader m = root.map("health");
      if (m.has("rate_hz")) c->health_rate_hz = m.in_range("rate_hz", 0.1, 100);
      m.finish();
    }
    root.finish();
  } catch (const config::YamlError& e) {
    return Status::error(StatusCode::kFormat, "%s", e.what());
  }
  return Status::ok();
}

Status load_bridge_config(const std::string& path, BridgeConfig* out) {
  std::string text;
  POINTACT_RETURN_IF_ERROR(core::read_file(path, &text));
  return parse_bridge_config(text, path, out);
}

Status read_api_key(const BridgeConfig& c, std::string* key) {
  key->clear();
  if (!c.api_key_env.empty()) {
    const char* v = std::getenv(c.api_key_env.c_str());
    if (v == nullptr || *v == '\0') {
      return Status::error(StatusCode::kNotFound, "server.api_key_env: environment variable %s is not set or empty",
                           c.api_key_env.c_str());
    }
    *key = v;
  } else if (!c.api_key_file.empty()) {
    std::string text;
    if (!core::read_file(c.api_key_file, &text).is_ok()) {
      return Status::error(StatusCode::kNotFound, "server.api_key_file: cannot read %s", c.api_key_file.c_str());
    }
    *key = text.substr(0, text.find_first_of("\r\n"));
    if (key->empty()) {
      return Status::error(StatusCode::kInvalidArgument, "server.api_key_file: %s is empty", c.api_key_file.c_str());
    }
  }
  return Status::ok();
}

std::string models_url(const std::string& chat_url) {
  const std::string tail = "/chat/completions";
  if (chat_url.size() > tail.size() && chat_url.compare(chat_url.size() - tail.size(), tail.size(), tail) == 0) {
    return chat_url.substr(0, chat_url.size() - tail.size()) + "/models";
  }
  return chat_url;
}

}  // namespace pointact::vlm
