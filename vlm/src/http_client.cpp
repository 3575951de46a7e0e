#include "pointact/vlm/http_client.h"

#include <curl/curl.h>

#include "pointact/core/clock.h"

namespace pointact::vlm {

namespace {

std::size_t on_body(char* data, std::size_t size, std::size_t n, void* ctx) {
  static_cast<std::string*>(ctx)->append(data, size * n);
  return size * n;
}

}  // namespace

void http_global_init() { curl_global_init(CURL_GLOBAL_DEFAULT); }

HttpResponse http_send(const HttpRequest& req) {
  HttpResponse res;
  CURL* curl = curl_easy_init();
  if (curl == nullptr) {
    res.transport_error = true;
    res.error = "curl_easy_init failed";
    return res;
  }
  curl_slist* headers = nullptr;
  for (const std::string& h : req.headers) headers = curl_slist_append(headers, h.c_str());
  curl_easy_setopt(curl, CURLOPT_URL, req.url.c_str());
  if (req.get) {
    curl_easy_setopt(curl, CURLOPT_HTTPGET, 1L);
  } else {
    curl_easy_setopt(curl, CURLOPT_POST, 1L);
    curl_easy_setopt(curl, CURLOPT_POSTFIELDS, req.body.data());
    curl_easy_setopt(curl, CURLOPT_POSTFIELDSIZE_LARGE, static_cast<curl_off_t>(req.body.size()));
  }
  curl_easy_setopt(curl, CURLOPT_HTTPHEADER, headers);
  curl_easy_setopt(curl, CURLOPT_CONNECTTIMEOUT_MS, req.connect_timeout_ms);
  curl_easy_setopt(curl, CURLOPT_TIMEOUT_MS, req.timeout_ms);
  curl_easy_setopt(curl, CURLOPT_NOSIGNAL, 1L);  // threads: no SIGALRM for DNS timeouts
  curl_easy_setopt(curl, CURLOPT_SSL_VERIFYPEER, req.verify_tls ? 1L : 0L);
  curl_easy_setopt(curl, CURLOPT_SSL_VERIFYHOST, req.verify_tls ? 2L : 0L);
  if (!req.ca_file.empty()) curl_easy_setopt(curl, CURLOPT_CAINFO, req.ca_file.c_str());
  curl_easy_setopt(curl, CURLOPT_WRITEFUNCTION, on_body);
  curl_easy_setopt(curl, CURLOPT_WRITEDATA, &res.body);
  // The multi interface, polled every 10 ms: a cancelled request is dropped within that, even while the
  // server is silent (curl's progress callback only runs about once a second then).
  CURLM* multi = curl_multi_init();
  curl_multi_add_handle(multi, curl);
  const std::int64_t t0 = core::monotonic_ns();
  CURLcode rc = CURLE_OK;
  int running = 1;
  while (running != 0) {
    if (curl_multi_perform(multi, &running) != CURLM_OK) {
      rc = CURLE_FAILED_INIT;
      break;
    }
    if (running == 0) break;
    if (req.cancel != nullptr && req.cancel->load(std::memory_order_acquire) != req.generation) {
      res.cancelled = true;
      break;
    }
    curl_multi_poll(multi, nullptr, 0, 10, nullptr);
  }
  if (!res.cancelled && rc == CURLE_OK) {
    int queued = 0;
    while (CURLMsg* m = curl_multi_info_read(multi, &queued)) {
      if (m->msg == CURLMSG_DONE) rc = m->data.result;
    }
  }
  curl_multi_remove_handle(multi, curl);
  curl_multi_cleanup(multi);
  res.latency_ns = core::monotonic_ns() - t0;
  if (res.cancelled) {
    res.error = "abandoned: a newer episode started";
  } else if (rc != CURLE_OK) {
    res.transport_error = true;
    res.error = curl_easy_strerror(rc);
  } else {
    long code = 0;
    curl_easy_getinfo(curl, CURLINFO_RESPONSE_CODE, &code);
    res.status = static_cast<int>(code);
  }
  curl_slist_free_all(headers);
  curl_easy_cleanup(curl);
  return res;
}

}  // namespace pointact::vlm
