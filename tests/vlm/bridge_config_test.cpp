// pointact-vlm's config and API key: the shipped example parses to the defaults; unknown formats, bad
// URLs, ambiguous or missing keys are errors naming the field (never the key).
#include "pointact/vlm/bridge_config.h"

#include <gtest/gtest.h>
#include <stdlib.h>

#include <cstdio>
#include <cstring>
#include <string>

#include "pointact/vlm/base64.h"
#include "pointact/vlm/chat_request.h"
#include "pointact/vlm/retry_policy.h"

namespace pointact::vlm {
namespace {

TEST(BridgeConfig, TheShippedExampleParsesToTheDefaults) {
  BridgeConfig c;
  const Status st = load_bridge_config(POINTACT_VLM_EXAMPLE_CONFIG, &c);
  ASSERT_TRUE(st.is_ok()) << st.message();
  const BridgeConfig d;
  EXPECT_EQ(c.url, d.url);
  EXPECT_EQ(c.model, d.model);
  EXPECT_EQ(c.format, ReplyFormat::kQwen3Vl);
  EXPECT_TRUE(c.verify_tls);
  EXPECT_EQ(c.retry.max_attempts, d.retry.max_attempts);
  EXPECT_EQ(c.reground_interval_ns, d.reground_interval_ns);
  EXPECT_EQ(models_url(c.url), "http://127.0.0.1:8000/v1/models");
}

TEST(BridgeConfig, BadValuesNameTheField) {
  const std::string server = "server:\n  url: http://h/v1/chat/completions\n  model: m\n";
  const struct {
    std::string text, expect;
  } cases[] = {
      {server + "format:\n  name: qwen2vl\n", "a.yaml:5: field 'format.name'"},
      {"server:\n  url: ftp://h\n  model: m\n", "server.url"},
      {"server:\n  url: http://h\n", "server.model"},
      {server + "  api_key_env: K\n  api_key_file: k.txt\n", "server.api_key_file"},
      {server + "format:\n  prompt: point at things\n", "must contain {task}"},
      {server + "retry:\n  max_attempts: 0\n", "retry.max_attempts"},
      {server + "retry:\n  initial_backoff_ms: 500\n  max_backoff_ms: 100\n", "retry.max_backoff_ms"},
      {server + "colour: red\n", "colour"},
      {server + "retry:\n  max_backoff_ms: 1e300\n", "retry.max_backoff_ms': expected a number in [1, 3600000]"},
      {server + "health:\n  rate_hz: 1e-300\n", "health.rate_hz': expected a number in [0.1, 100]"},
  };
  for (const auto& c : cases) {
    BridgeConfig cfg;
    const Status st = parse_bridge_config(c.text, "a.yaml", &cfg);
    EXPECT_FALSE(st.is_ok()) << c.text;
    EXPECT_NE(std::string(st.message()).find(c.expect), std::string::npos) << c.text << " -> " << st.message();
  }
}

TEST(BridgeConfig, TheApiKeyComesFromItsVariableOrFileAndErrorsNameWhere) {
  BridgeConfig c;
  std::string key;
  EXPECT_TRUE(read_api_key(c, &key).is_ok());
  EXPECT_EQ(key, "");
  c.api_key_env = "POINTACT_TEST_VLM_KEY";
  unsetenv("POINTACT_TEST_VLM_KEY");
  Status st = read_api_key(c, &key);
  EXPECT_FALSE(st.is_ok());
  EXPECT_NE(std::strstr(st.message(), "POINTACT_TEST_VLM_KEY"), nullptr);
  setenv("POINTACT_TEST_VLM_KEY", "sk-secret-123", 1);
  ASSERT_TRUE(read_api_key(c, &key).is_ok());
  EXPECT_EQ(key, "sk-secret-123");
  c.api_key_env.clear();
  c.api_key_file = ::testing::TempDir() + "/no_such_key_file";
  st = read_api_key(c, &key);
  EXPECT_FALSE(st.is_ok());
  EXPECT_NE(std::strstr(st.message(), "cannot read"), nullptr);
  const std::string path = ::testing::TempDir() + "/vlm_key.txt";
  std::FILE* f = std::fopen(path.c_str(), "w");
  ASSERT_NE(f, nullptr);
  std::fputs("sk-from-file\n", f);
  std::fclose(f);
  c.api_key_file = path;
  ASSERT_TRUE(read_api_key(c, &key).is_ok());
  EXPECT_EQ(key, "sk-from-file");
}

TEST(ChatRequest, TheRequestIsOpenAiShapedAndTheAnswerIsRead) {
  const std::string body = make_chat_request("qwen", "Task: \"x\"", "QUJD", 128);
  EXPECT_NE(body.find("\"temperature\":0"), std::string::npos) << body;
  EXPECT_NE(body.find("\"max_tokens\":128"), std::string::npos);
  EXPECT_NE(body.find("data:image/jpeg;base64,QUJD"), std::string::npos);
  EXPECT_NE(body.find("\"role\":\"user\""), std::string::npos);
  ChatAnswer a;
  ASSERT_TRUE(
      parse_chat_response(R"({"model": "q", "choices": [{"message": {"role": "assistant", "content": "[1]"}}]})", &a)
          .is_ok());
  EXPECT_EQ(a.content, "[1]");
  EXPECT_EQ(a.model, "q");
  ASSERT_TRUE(
      parse_chat_response(R"({"choices": [{"message": {"content": [{"type": "text", "text": "ab"}]}}]})", &a).is_ok());
  EXPECT_EQ(a.content, "ab");
  for (const char* bad : {"<html>", "{}", R"({"choices": []})", R"({"choices": [{"message": {"content": 5}}]})",
                          R"({"choices": [{"message": {"content": ""}}]})"}) {
    EXPECT_FALSE(parse_chat_response(bad, &a).is_ok()) << bad;
  }
}

TEST(RetryPolicy, RetriesTransportErrors429And5xxWithGrowingJitteredWaits) {
  HttpResponse r;
  r.transport_error = true;
  EXPECT_TRUE(retryable(r));
  r.transport_error = false;
  for (int s : {429, 500, 502, 503}) {
    r.status = s;
    EXPECT_TRUE(retryable(r)) << s;
  }
  for (int s : {400, 401, 403, 404, 422}) {
    r.status = s;
    EXPECT_FALSE(retryable(r)) << s;
  }
  r.transport_error = true;
  r.cancelled = true;
  EXPECT_FALSE(retryable(r));
  RetryPolicy p;
  p.initial_backoff_ns = 100;
  p.max_backoff_ns = 1000;
  EXPECT_EQ(backoff_ns(p, 1, 1.0), 100);
  EXPECT_EQ(backoff_ns(p, 2, 1.0), 200);
  EXPECT_EQ(backoff_ns(p, 3, 0.0), 200);  // jitter: half of 400
  EXPECT_EQ(backoff_ns(p, 10, 1.0), 1000);
}

TEST(Base64, RoundTripsAndRefusesGarbage) {
  for (const std::string& s : {std::string(), std::string("a"), std::string("ab"), std::string("abc"),
                               std::string("abcd"), std::string("\0\xff\x10", 3)}) {
    std::string back;
    ASSERT_TRUE(base64_decode(base64_encode(reinterpret_cast<const std::uint8_t*>(s.data()), s.size()), &back));
    EXPECT_EQ(back, s);
  }
  EXPECT_EQ(base64_encode(reinterpret_cast<const std::uint8_t*>("Man"), 3), "TWFu");
  std::string out;
  EXPECT_FALSE(base64_decode("TWF", &out));
  EXPECT_FALSE(base64_decode("TW!u", &out));
  EXPECT_FALSE(base64_decode("T=Fu", &out));
}

}  // namespace
}  // namespace pointact::vlm
