// The bridge's HTTP: one POST or GET through libcurl, with connect and total timeouts, TLS verification
// on unless configured off, and cancellation (a newer episode abandons the request in flight).
#pragma once

#include <atomic>
#include <cstdint>
#include <string>
#include <vector>

namespace pointact::vlm {

struct HttpRequest {
  std::string url;
  std::string body;  ///< POST body (JSON); empty with get = true
  bool get = false;
  std::vector<std::string> headers;  ///< "Name: value"
  long connect_timeout_ms = 2000;
  long timeout_ms = 20000;
  bool verify_tls = true;
  std::string ca_file;  ///< "" = the system's CA store
  /// Abandon the request as soon as *cancel != generation (checked while it runs).
  const std::atomic<std::uint64_t>* cancel = nullptr;
  std::uint64_t generation = 0;
};

struct HttpResponse {
  int status = 0;  ///< HTTP status; 0 when no response arrived
  std::string body;
  bool transport_error = false;  ///< no complete response: refused, reset, timed out, truncated, TLS
  bool cancelled = false;
  std::string error;  ///< libcurl's words for a transport error
  std::int64_t latency_ns = 0;
};

/// Must be called once per process before any request (curl_global_init).
void http_global_init();
HttpResponse http_send(const HttpRequest& request);

}  // namespace pointact::vlm
