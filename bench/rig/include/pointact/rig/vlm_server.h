// A local OpenAI-compatible chat-completions server (loopback only) standing in for vLLM / llama.cpp's
// server in tests and the demo: it checks each request as a real server would (model name, message
// schema, the image decodes, its size), asks an answer function (the rig's oracle) for the reply in the
// configured point format, and has fault modes for the bridge's tests.
#pragma once

#include <atomic>
#include <cstdint>
#include <deque>
#include <functional>
#include <memory>
#include <mutex>
#include <string>
#include <thread>
#include <vector>

#include "pointact/core/status.h"

namespace pointact::rig {

enum class VlmFault {
  kLatency,        ///< answer after VlmServerConfig::fault_latency_s
  kHttp500,        ///< 500 Internal Server Error
  kHttp429,        ///< 429 Too Many Requests
  kMalformedBody,  ///< 200 with a body that is not a chat completion
  kTruncatedBody,  ///< 200 whose body stops half-way (connection closed)
  kReset,          ///< connection reset without an answer
  kWrongSize,      ///< a reply with coordinates for an image 2.56× larger (pixels of another size)
  kBadReply,       ///< a well-formed completion whose text is a malformed point reply
};
const char* vlm_fault_name(VlmFault f);
bool vlm_fault_from_name(const std::string& name, VlmFault* out);

struct VlmServerConfig {
  int port = 0;  ///< 0: any free port (see port())
  std::string model = "pointact-rig-oracle";
  int expect_width = 0, expect_height = 0;  ///< 0: any size
  double fault_latency_s = 1.0;
};

/// What the server saw in one chat request.
struct VlmRequestSeen {
  std::string prompt;
  int width = 0, height = 0;
  std::vector<std::uint8_t> rgb;  ///< decoded image, row-major RGB
};

/// The reply text for a request; coordinates are multiplied by `coord_scale` (1 but for kWrongSize).
using VlmAnswerFn =
    std::function<bool(const VlmRequestSeen& req, double coord_scale, std::string* content, std::string* error)>;

class VlmServer {
 public:
  static Status start(const VlmServerConfig& config, VlmAnswerFn answer, std::unique_ptr<VlmServer>* out);
  ~VlmServer();
  VlmServer(const VlmServer&) = delete;
  VlmServer& operator=(const VlmServer&) = delete;

  int port() const { return port_; }
  std::string url() const;  ///< http://127.0.0.1:PORT/v1/chat/completions
  /// Faults applied to the next requests, one each, in order.
  void push_fault(VlmFault f);
  /// Faults pushed but not yet applied to a request.
  int pending_faults() const;
  int chat_requests() const { return chat_requests_.load(); }
  /// Requests whose client hung up while the server was still thinking (kLatency): cancelled ones.
  int hangups() const { return hangups_.load(); }
  VlmRequestSeen last_request() const;

 private:
  VlmServer() = default;
  void serve();
  void handle(int fd);

  VlmServerConfig cfg_;
  VlmAnswerFn answer_;
  int listen_fd_ = -1, port_ = 0;
  std::atomic<bool> stop_{false};
  std::atomic<int> chat_requests_{0}, hangups_{0};
  mutable std::mutex mu_;
  std::deque<VlmFault> faults_;
  VlmRequestSeen last_;
  std::thread thread_;
};

}  // namespace pointact::rig
