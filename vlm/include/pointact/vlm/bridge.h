// The bridge between pointactd and a VLM server. It keeps the newest rt/pointact/vlm_image and the
// instruction; on a new episode or instruction, and when pointactd's health asks for a grounding
// (grounding_request), it sends that image and the prompt to the chat-completions endpoint on a worker
// thread (retries with backoff; a newer episode abandons the request), and publishes a Grounding for
// exactly the image it sent: the raw reply, the parsed points, the model and the latency. Its own state
// goes out on rt/pointact/vlm_health.
#pragma once

#include <atomic>
#include <condition_variable>
#include <cstdint>
#include <memory>
#include <mutex>
#include <string>
#include <thread>

#include "pointact/core/latency_stats.h"
#include "pointact/dds/endpoint.h"
#include "pointact/vlm/bridge_config.h"
#include "pointact/vlm/chat_request.h"
#include "pointact/vlm/http_client.h"

namespace pointact::vlm {

struct BridgeStats {
  std::uint64_t requests = 0;       ///< grounding requests started
  std::uint64_t http_attempts = 0;  ///< HTTP attempts, retries included
  std::uint64_t failures = 0;       ///< requests that ended without a reply
  std::uint64_t groundings = 0;     ///< Groundings published
  std::uint64_t parsed = 0;         ///< of those, with points the bridge could parse
  std::uint64_t cancelled = 0;      ///< abandoned for a newer episode
  core::LatencyStats round_trip;    ///< request start → reply, ns (retries included)
};

class Bridge {
 public:
  using LogFn = void (*)(const char* line);
  static Status create(const BridgeConfig& config, std::string api_key, dds_entity_t participant,
                       std::unique_ptr<Bridge>* out, LogFn log = nullptr);
  ~Bridge();
  Bridge(const Bridge&) = delete;
  Bridge& operator=(const Bridge&) = delete;

  /// Runs until *stop (polling DDS every 5 ms); the worker is joined before it returns.
  void run(const std::atomic<bool>* stop);
  /// A copy of the counters (thread-safe).
  BridgeStats stats() const;

 private:
  Bridge() = default;
  struct Job {
    std::uint64_t generation = 0, episode_id = 0;
    std::string task, jpeg;
    std::int64_t image_stamp_ns = 0;
    std::uint32_t width = 0, height = 0;
  };
  struct Result {
    Job job;
    bool answered = false;  ///< a chat answer with text arrived
    ChatAnswer answer;
    HttpResponse last;  ///< the last attempt
    int attempts = 0;
    std::int64_t total_ns = 0;
    std::uint32_t reasons = 0;  ///< VlmHealth reasons of this request
    std::string detail;
  };
  void worker_main();
  Result perform(const Job& job);
  bool publish(const Result& r);
  void publish_health();
  void log(const char* fmt, ...) __attribute__((format(printf, 2, 3)));

  BridgeConfig cfg_;
  std::string api_key_, prompt_;
  LogFn log_fn_ = nullptr;
  dds::Reader<msgs::CompressedImage> image_rd_;
  dds::Reader<msgs::Instruction> instruction_rd_;
  dds::Reader<msgs::Health> health_rd_;
  dds::Writer<msgs::Grounding> grounding_wr_;
  dds::Writer<msgs::VlmHealth> vlm_health_wr_;
  std::unique_ptr<msgs::CompressedImage> image_ = std::make_unique<msgs::CompressedImage>();
  std::unique_ptr<msgs::Grounding> grounding_ = std::make_unique<msgs::Grounding>();

  // Main-thread state.
  std::uint64_t episode_id_ = 0;
  std::string task_;
  bool have_episode_ = false, want_request_ = false, in_flight_ = false;
  std::string image_jpeg_;
  std::int64_t image_stamp_ns_ = 0;
  std::uint32_t image_w_ = 0, image_h_ = 0;
  bool image_since_instruction_ = false;
  std::int64_t last_request_end_mono_ = 0, want_since_mono_ = 0;
  std::int64_t last_sent_stamp_ns_ = 0;
  std::uint32_t reasons_ = 0;
  bool last_answered_ = true;
  int last_http_status_ = 0;
  std::uint32_t last_latency_us_ = 0;
  std::string detail_;

  // Shared with the worker.
  std::atomic<std::uint64_t> generation_{0};
  mutable std::mutex mu_;
  std::condition_variable cv_;
  bool job_ready_ = false, result_ready_ = false, quit_ = false;
  Job job_;
  Result result_;
  BridgeStats stats_;
  std::thread worker_;
};

}  // namespace pointact::vlm
