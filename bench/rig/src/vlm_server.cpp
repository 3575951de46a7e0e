#include "pointact/rig/vlm_server.h"

#include <arpa/inet.h>
#include <netinet/in.h>
#include <poll.h>
#include <sys/socket.h>
#include <unistd.h>

#include <chrono>
#include <cstring>
#include <nlohmann/json.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "pointact/vlm/base64.h"

namespace pointact::rig {

namespace {

constexpr std::size_t kMaxRequestBytes = 32u << 20;

const char* reason_phrase(int status) {
  switch (status) {
    case 200:
      return "OK";
    case 400:
      return "Bad Request";
    case 404:
      return "Not Found";
    case 413:
      return "Payload Too Large";
    case 429:
      return "Too Many Requests";
    default:
      return "Internal Server Error";
  }
}

void send_all(int fd, const std::string& data) {
  std::size_t sent = 0;
  while (sent < data.size()) {
    const ssize_t n = ::send(fd, data.data() + sent, data.size() - sent, MSG_NOSIGNAL);
    if (n <= 0) return;  // the client went away (a cancelled request)
    sent += static_cast<std::size_t>(n);
  }
}

std::string http_response(int status, const std::string& body, std::size_t claimed_length = 0) {
  return "HTTP/1.1 " + std::to_string(status) + " " + reason_phrase(status) +
         "\r\nContent-Type: application/json\r\nContent-Length: " +
         std::to_string(claimed_length != 0 ? claimed_length : body.size()) + "\r\nConnection: close\r\n\r\n" + body;
}

std::string error_body(const std::string& message, const char* type) {
  return nlohmann::json{{"error", {{"message", message}, {"type", type}}}}.dump();
}

// Reads one request: headers, then Content-Length bytes of body. False on a malformed or oversized one.
bool read_request(int fd, std::string* head, std::string* body) {
  std::string buf;
  char chunk[65536];
  std::size_t header_end = std::string::npos;
  while (header_end == std::string::npos) {
    const ssize_t n = ::recv(fd, chunk, sizeof chunk, 0);
    if (n <= 0) return false;
    buf.append(chunk, static_cast<std::size_t>(n));
    header_end = buf.find("\r\n\r\n");
    if (buf.size() > 65536 && header_end == std::string::npos) return false;
  }
  *head = buf.substr(0, header_end);
  std::size_t length = 0;
  std::string lower = "\r\n" + *head;  // a header starts a line: "x-content-length:" is not it
  for (char& c : lower) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  const std::size_t cl = lower.find("\r\ncontent-length:");
  if (cl != std::string::npos) length = std::strtoull(lower.c_str() + cl + 17, nullptr, 10);
  if (length > kMaxRequestBytes) return false;
  *body = buf.substr(header_end + 4);
  while (body->size() < length) {
    const ssize_t n = ::recv(fd, chunk, sizeof chunk, 0);
    if (n <= 0) return false;
    body->append(chunk, static_cast<std::size_t>(n));
  }
  return true;
}

}  // namespace

const char* vlm_fault_name(VlmFault f) {
  switch (f) {
    case VlmFault::kLatency:
      return "latency";
    case VlmFault::kHttp500:
      return "http500";
    case VlmFault::kHttp429:
      return "http429";
    case VlmFault::kMalformedBody:
      return "malformed_body";
    case VlmFault::kTruncatedBody:
      return "truncated_body";
    case VlmFault::kReset:
      return "reset";
    case VlmFault::kWrongSize:
      return "wrong_size";
    case VlmFault::kBadReply:
      return "bad_reply";
  }
  return "unknown";
}

bool vlm_fault_from_name(const std::string& name, VlmFault* out) {
  for (int i = 0; i <= static_cast<int>(VlmFault::kBadReply); ++i) {
    if (name == vlm_fault_name(static_cast<VlmFault>(i))) {
      *out = static_cast<VlmFault>(i);
      return true;
    }
  }
  return false;
}

Status VlmServer::start(const VlmServerConfig& config, VlmAnswerFn answer, std::unique_ptr<VlmServer>* out) {
  std::unique_ptr<VlmServer> s(new VlmServer());
  s->cfg_ = config;
  s->answer_ = std::move(answer);
  s->listen_fd_ = ::socket(AF_INET, SOCK_STREAM | SOCK_CLOEXEC, 0);
  if (s->listen_fd_ < 0) return Status::error(StatusCode::kUnavailable, "vlm-server: socket: %s", std::strerror(errno));
  const int one = 1;
  ::setsockopt(s->listen_fd_, SOL_SOCKET, SO_REUSEADDR, &one, sizeof one);
  sockaddr_in addr{};
  addr.sin_family = AF_INET;
  addr.sin_addr.s_addr = htonl(INADDR_LOOPBACK);  // loopback only: never reachable from the network
  addr.sin_port = htons(static_cast<std::uint16_t>(config.port));
  if (::bind(s->listen_fd_, reinterpret_cast<sockaddr*>(&addr), sizeof addr) != 0 || ::listen(s->listen_fd_, 8) != 0) {
    const int e = errno;
    ::close(s->listen_fd_);
    s->listen_fd_ = -1;
    return Status::error(StatusCode::kUnavailable, "vlm-server: cannot listen on 127.0.0.1:%d: %s", config.port,
                         std::strerror(e));
  }
  socklen_t len = sizeof addr;
  ::getsockname(s->listen_fd_, reinterpret_cast<sockaddr*>(&addr), &len);
  s->port_ = ntohs(addr.sin_port);
  VlmServer* raw = s.get();
  s->thread_ = std::thread([raw] { raw->serve(); });
  *out = std::move(s);
  return Status::ok();
}

VlmServer::~VlmServer() {
  stop_ = true;
  if (thread_.joinable()) thread_.join();
  if (listen_fd_ >= 0) ::close(listen_fd_);
}

std::string VlmServer::url() const { return "http://127.0.0.1:" + std::to_string(port_) + "/v1/chat/completions"; }

void VlmServer::push_fault(VlmFault f) {
  std::lock_guard<std::mutex> lock(mu_);
  faults_.push_back(f);
}

int VlmServer::pending_faults() const {
  std::lock_guard<std::mutex> lock(mu_);
  return static_cast<int>(faults_.size());
}

VlmRequestSeen VlmServer::last_request() const {
  std::lock_guard<std::mutex> lock(mu_);
  return last_;
}

void VlmServer::serve() {
  while (!stop_) {
    pollfd p{listen_fd_, POLLIN, 0};
    if (::poll(&p, 1, 50) <= 0) continue;
    const int fd = ::accept4(listen_fd_, nullptr, nullptr, SOCK_CLOEXEC);
    if (fd < 0) continue;
    timeval tv{5, 0};
    ::setsockopt(fd, SOL_SOCKET, SO_RCVTIMEO, &tv, sizeof tv);
    handle(fd);
    ::close(fd);
  }
}

void VlmServer::handle(int fd) {
  std::string head, body;
  if (!read_request(fd, &head, &body)) {
    send_all(fd, http_response(400, error_body("malformed HTTP request", "invalid_request_error")));
    return;
  }
  const bool get_models = head.rfind("GET /v1/models", 0) == 0;
  if (get_models) {
    send_all(
        fd, http_response(
                200, nlohmann::json{{"object", "list"}, {"data", {{{"id", cfg_.model}, {"object", "model"}}}}}.dump()));
    return;
  }
  if (head.rfind("POST /v1/chat/completions", 0) != 0) {
    send_all(fd, http_response(404, error_body("no such endpoint", "invalid_request_error")));
    return;
  }
  ++chat_requests_;
  bool have_fault = false;
  VlmFault fault = VlmFault::kLatency;
  {
    std::lock_guard<std::mutex> lock(mu_);
    if (!faults_.empty()) {
      fault = faults_.front();
      faults_.pop_front();
      have_fault = true;
    }
  }
  if (have_fault && fault == VlmFault::kReset) {
    const linger l{1, 0};  // close with RST, as a crashing server does
    ::setsockopt(fd, SOL_SOCKET, SO_LINGER, &l, sizeof l);
    return;
  }
  if (have_fault && fault == VlmFault::kHttp500) {
    send_all(fd, http_response(500, error_body("the model crashed", "server_error")));
    return;
  }
  if (have_fault && fault == VlmFault::kHttp429) {
    send_all(fd, http_response(429, error_body("rate limit reached", "rate_limit_error")));
    return;
  }
  // Checked as vLLM would: JSON, the served model's name, one user message with text and one image.
  const nlohmann::json j = nlohmann::json::parse(body, nullptr, false);
  auto bad = [&](int status, const std::string& message) {
    send_all(fd, http_response(status, error_body(message, "invalid_request_error")));
  };
  if (j.is_discarded() || !j.is_object()) return bad(400, "request body is not a JSON object");
  if (j.value("model", "") != cfg_.model) return bad(404, "The model `" + j.value("model", "") + "` does not exist.");
  if (!j.contains("messages") || !j["messages"].is_array() || j["messages"].empty()) {
    return bad(400, "messages must be a non-empty array");
  }
  const nlohmann::json& msg = j["messages"].back();
  if (!msg.is_object() || msg.value("role", "") != "user" || !msg.contains("content") || !msg["content"].is_array()) {
    return bad(400, "the last message must be a user message with content parts");
  }
  VlmRequestSeen seen;
  std::string jpeg_b64;
  for (const nlohmann::json& part : msg["content"]) {
    const std::string type = part.is_object() ? part.value("type", "") : "";
    if (type == "text" && part.contains("text") && part["text"].is_string()) {
      seen.prompt += part["text"].get<std::string>();
    } else if (type == "image_url" && part.contains("image_url") && part["image_url"].is_object()) {
      const std::string url = part["image_url"].value("url", "");
      const std::string prefix = "data:image/jpeg;base64,";
      if (url.rfind(prefix, 0) != 0) return bad(400, "image_url must be a data:image/jpeg;base64 URL");
      jpeg_b64 = url.substr(prefix.size());
    } else {
      return bad(400, "unknown content part");
    }
  }
  if (seen.prompt.empty() || jpeg_b64.empty()) return bad(400, "a text part and an image part are both required");
  std::string jpeg;
  if (!vlm::base64_decode(jpeg_b64, &jpeg)) return bad(400, "the image is not valid base64");
  const cv::Mat raw(1, static_cast<int>(jpeg.size()), CV_8UC1, jpeg.data());
  const cv::Mat bgr = cv::imdecode(raw, cv::IMREAD_COLOR);
  if (bgr.empty()) return bad(400, "the image does not decode");
  if ((cfg_.expect_width != 0 && bgr.cols != cfg_.expect_width) ||
      (cfg_.expect_height != 0 && bgr.rows != cfg_.expect_height)) {
    return bad(400, "unexpected image size " + std::to_string(bgr.cols) + "x" + std::to_string(bgr.rows));
  }
  cv::Mat rgb;
  cv::cvtColor(bgr, rgb, cv::COLOR_BGR2RGB);
  seen.width = rgb.cols;
  seen.height = rgb.rows;
  seen.rgb.assign(rgb.data, rgb.data + rgb.total() * 3);
  {
    std::lock_guard<std::mutex> lock(mu_);
    last_ = seen;
  }
  if (have_fault && fault == VlmFault::kLatency) {
    // Thinking, until the time is up or the client hangs up (a cancelled request frees the server).
    const auto end = std::chrono::steady_clock::now() + std::chrono::duration<double>(cfg_.fault_latency_s);
    while (!stop_ && std::chrono::steady_clock::now() < end) {
      char byte;
      if (::recv(fd, &byte, 1, MSG_PEEK | MSG_DONTWAIT) == 0) {
        ++hangups_;
        return;
      }
      std::this_thread::sleep_for(std::chrono::milliseconds(5));
    }
  }
  if (have_fault && fault == VlmFault::kMalformedBody) {
    send_all(fd, http_response(200, "<html><body>502 Bad Gateway</body></html>"));
    return;
  }
  std::string content, error;
  if (have_fault && fault == VlmFault::kBadReply) {
    content = "The red cube is on the left of the table and the plate is on the right.";
  } else if (!answer_(seen, have_fault && fault == VlmFault::kWrongSize ? 2.56 : 1.0, &content, &error)) {
    send_all(fd, http_response(500, error_body("oracle: " + error, "server_error")));
    return;
  }
  const std::string reply =
      nlohmann::json{
          {"id", "chatcmpl-rig-" + std::to_string(chat_requests_.load())},
          {"object", "chat.completion"},
          {"model", cfg_.model},
          {"choices",
           {{{"index", 0}, {"message", {{"role", "assistant"}, {"content", content}}}, {"finish_reason", "stop"}}}}}
          .dump();
  if (have_fault && fault == VlmFault::kTruncatedBody) {
    send_all(fd, http_response(200, reply.substr(0, reply.size() / 2), reply.size()));
    return;
  }
  send_all(fd, http_response(200, reply));
}

}  // namespace pointact::rig
