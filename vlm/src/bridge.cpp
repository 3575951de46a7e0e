#include "pointact/vlm/bridge.h"

#include <algorithm>
#include <cmath>
#include <cstdarg>
#include <cstdio>
#include <cstring>
#include <random>

#include "pointact/core/clock.h"
#include "pointact/vlm/base64.h"
#include "pointact/vlm/vlm_reply.h"

namespace pointact::vlm {

namespace {

void default_log(const char* line) {
  std::fprintf(stderr, "%s\n", line);
  std::fflush(stderr);
}

std::string text_of(const std::uint8_t* data, std::uint32_t length, std::size_t capacity) {
  return std::string(reinterpret_cast<const char*>(data), std::min<std::size_t>(length, capacity));
}

// A wait that ends early when a newer episode starts (or the bridge quits).
bool wait_cancellable(const std::atomic<std::uint64_t>& generation, std::uint64_t mine, const bool& quit,
                      std::int64_t ns) {
  const std::int64_t end = core::monotonic_ns() + ns;
  while (core::monotonic_ns() < end) {
    if (generation.load(std::memory_order_acquire) != mine || quit) return false;
    core::sleep_until_monotonic(std::min(end, core::monotonic_ns() + 10'000'000));
  }
  return true;
}

}  // namespace

Status Bridge::create(const BridgeConfig& config, std::string api_key, dds_entity_t pp, std::unique_ptr<Bridge>* out,
                      LogFn log) {
  std::unique_ptr<Bridge> b(new Bridge());
  b->cfg_ = config;
  b->api_key_ = std::move(api_key);
  b->prompt_ = config.prompt.empty() ? default_prompt(config.format) : config.prompt;
  b->log_fn_ = log != nullptr ? log : default_log;
  POINTACT_RETURN_IF_ERROR(b->image_rd_.create(pp));
  POINTACT_RETURN_IF_ERROR(b->instruction_rd_.create(pp));
  POINTACT_RETURN_IF_ERROR(b->health_rd_.create(pp));
  POINTACT_RETURN_IF_ERROR(b->grounding_wr_.create(pp));
  POINTACT_RETURN_IF_ERROR(b->vlm_health_wr_.create(pp));
  std::memset(b->image_.get(), 0, sizeof(msgs::CompressedImage));
  Bridge* raw = b.get();
  b->worker_ = std::thread([raw] { raw->worker_main(); });
  *out = std::move(b);
  return Status::ok();
}

Bridge::~Bridge() {
  {
    std::lock_guard<std::mutex> lock(mu_);
    quit_ = true;
  }
  generation_.fetch_add(1, std::memory_order_acq_rel);  // abandons a request in flight
  cv_.notify_all();
  if (worker_.joinable()) worker_.join();
}

BridgeStats Bridge::stats() const {
  std::lock_guard<std::mutex> lock(mu_);
  return stats_;
}

void Bridge::log(const char* fmt, ...) {
  char line[512];
  va_list ap;
  va_start(ap, fmt);
  std::vsnprintf(line, sizeof line, fmt, ap);
  va_end(ap);
  log_fn_(line);
}

void Bridge::worker_main() {
  for (;;) {
    Job job;
    {
      std::unique_lock<std::mutex> lock(mu_);
      cv_.wait(lock, [this] { return job_ready_ || quit_; });
      if (quit_) return;
      job = std::move(job_);
      job_ready_ = false;
    }
    Result r = perform(job);
    std::lock_guard<std::mutex> lock(mu_);
    result_ = std::move(r);
    result_ready_ = true;
  }
}

Bridge::Result Bridge::perform(const Job& job) {
  Result r;
  r.job = job;
  HttpRequest req;
  req.url = cfg_.url;
  req.headers = {"Content-Type: application/json"};
  if (!api_key_.empty()) req.headers.push_back("Authorization: Bearer " + api_key_);
  req.connect_timeout_ms = cfg_.connect_timeout_ms;
  req.timeout_ms = cfg_.timeout_ms;
  req.verify_tls = cfg_.verify_tls;
  req.ca_file = cfg_.ca_file;
  req.cancel = &generation_;
  req.generation = job.generation;
  req.body = make_chat_request(cfg_.model, fill_prompt(prompt_, job.task),
                               base64_encode(reinterpret_cast<const std::uint8_t*>(job.jpeg.data()), job.jpeg.size()),
                               cfg_.max_tokens);
  std::mt19937_64 rng(job.generation * 7919 + static_cast<std::uint64_t>(job.image_stamp_ns));
  std::uniform_real_distribution<double> jitter(0.0, 1.0);
  const std::int64_t t0 = core::monotonic_ns();
  for (r.attempts = 1;; ++r.attempts) {
    r.last = http_send(req);
    {
      std::lock_guard<std::mutex> lock(mu_);
      ++stats_.http_attempts;
    }
    if (r.last.cancelled) break;
    if (!r.last.transport_error && r.last.status == 200) {
      const Status st = parse_chat_response(r.last.body, &r.answer);
      if (st.is_ok()) {
        r.answered = true;
      } else {
        r.reasons |= msgs::bit(msgs::VlmReason::kMalformed);
        r.detail = st.message();
      }
      break;
    }
    r.reasons |=
        r.last.transport_error ? msgs::bit(msgs::VlmReason::kUnreachable) : msgs::bit(msgs::VlmReason::kHttpError);
    r.detail = r.last.transport_error ? "request failed: " + r.last.error
                                      : "HTTP " + std::to_string(r.last.status) + ": " + r.last.body.substr(0, 120);
    if (!retryable(r.last) || r.attempts >= cfg_.retry.max_attempts) {
      r.reasons |= msgs::bit(msgs::VlmReason::kGaveUp);
      r.detail += retryable(r.last) ? " (gave up after " + std::to_string(r.attempts) + " attempts)"
                                    : " (not retried: the request itself was refused)";
      break;
    }
    bool quit = false;
    {
      std::lock_guard<std::mutex> lock(mu_);
      quit = quit_;
    }
    if (!wait_cancellable(generation_, job.generation, quit, backoff_ns(cfg_.retry, r.attempts, jitter(rng)))) {
      r.last.cancelled = true;
      break;
    }
  }
  r.total_ns = core::monotonic_ns() - t0;
  if (r.total_ns > cfg_.slow_ns) r.reasons |= msgs::bit(msgs::VlmReason::kSlow);
  return r;
}

bool Bridge::publish(const Result& r) {
  // pointactd must judge the very text the bridge judged: a reply that does not fit the Grounding, or
  // holds a NUL (the wire's text ends there), is not forwarded at all.
  if (r.answer.content.size() > msgs::kReplyCapacity || r.answer.content.find('\0') != std::string::npos) {
    reasons_ |= msgs::bit(msgs::VlmReason::kMalformed);
    detail_ = "the VLM's answer is " + std::to_string(r.answer.content.size()) +
              " bytes or holds a NUL: not a point reply (max_tokens too large?)";
    return false;
  }
  msgs::Grounding& g = *grounding_;
  std::memset(&g, 0, sizeof g);
  g.source_stamp_ns = r.job.image_stamp_ns;  // the image actually sent, never a newer one
  g.episode_id = r.job.episode_id;
  g.image_width = r.job.width;
  g.image_height = r.job.height;
  g.coord_mode = static_cast<std::uint8_t>(msgs::CoordMode::kNormalized1000);
  g.reply_format = static_cast<std::uint8_t>(cfg_.format);
  g.reply_length = msgs::set_text(g.reply, sizeof g.reply, r.answer.content.c_str());
  const std::string model = r.answer.model.empty() ? cfg_.model : r.answer.model;
  g.model_length = msgs::set_text(g.model, sizeof g.model, model.c_str());
  g.request_latency_us = static_cast<std::uint32_t>(std::min<std::int64_t>(r.total_ns / 1000, UINT32_MAX));
  VlmReply reply;
  char error[160] = {};
  const bool parsed =
      parse_vlm_reply(cfg_.format, r.answer.content.data(), r.answer.content.size(), &reply, error, sizeof error);
  bool in_range = parsed;
  for (int i = 0; parsed && i < 2; ++i) {
    const VlmPoint& p = reply.points[i];
    in_range = in_range && p.x >= 0 && p.x <= 1000 && p.y >= 0 && p.y <= 1000;
  }
  // The points only when the reply is a good one; the reply always, so pointactd (the trust boundary)
  // judges it and says why on its own health.
  if (parsed && in_range) {
    g.num_points = 2;
    for (int i = 0; i < 2; ++i) {
      const VlmPoint& p = reply.points[i];
      auto& out = g.points[p.role];
      out.u = p.x;
      out.v = p.y;
      out.role = static_cast<std::uint8_t>(p.role);
      msgs::set_text(out.label, sizeof out.label, p.label);
    }
  } else {
    reasons_ |= msgs::bit(msgs::VlmReason::kMalformed);
    detail_ = parsed ? "the VLM answered points outside [0, 1000] (another image size?)" : std::string(error);
  }
  const Status st = grounding_wr_.write(g);
  if (!st.is_ok()) log("pointact-vlm: %s", st.message());
  std::lock_guard<std::mutex> lock(mu_);
  ++stats_.groundings;
  if (parsed && in_range) ++stats_.parsed;
  return true;
}

void Bridge::publish_health() {
  msgs::VlmHealth h{};
  h.stamp_ns = core::now_ns();
  // Fault: the last request ended without a reply. A reply after retries, a slow or a malformed one is
  // degraded: the bridge works, not well.
  h.state = static_cast<std::uint8_t>(!last_answered_ && reasons_ != 0 ? msgs::VlmState::kFault
                                      : reasons_ != 0                  ? msgs::VlmState::kDegraded
                                                                       : msgs::VlmState::kOk);
  h.reasons = reasons_;
  h.episode_id = episode_id_;
  h.last_http_status = last_http_status_;
  h.last_latency_us = last_latency_us_;
  {
    std::lock_guard<std::mutex> lock(mu_);
    h.requests = stats_.requests;
    h.failures = stats_.failures;
    h.groundings = stats_.groundings;
    h.latency_p50_us = static_cast<std::uint32_t>(stats_.round_trip.percentile(50) / 1000);
    h.latency_p99_us = static_cast<std::uint32_t>(stats_.round_trip.percentile(99) / 1000);
  }
  msgs::set_text(h.detail, sizeof h.detail, detail_.c_str());
  (void)vlm_health_wr_.write(h);
}

void Bridge::run(const std::atomic<bool>* stop) {
  const auto health_period = static_cast<std::int64_t>(1e9 / cfg_.health_rate_hz);
  std::int64_t next_health = core::monotonic_ns();
  msgs::Instruction ins{};
  msgs::Health health{};
  while (!stop->load(std::memory_order_acquire)) {
    const std::int64_t mono = core::monotonic_ns();
    if (instruction_rd_.take(&ins)) {
      const std::string task = text_of(ins.text, ins.text_length, sizeof ins.text);
      if (!have_episode_ || ins.episode_id != episode_id_ || task != task_) {
        have_episode_ = true;
        episode_id_ = ins.episode_id;
        task_ = task;
        want_request_ = true;
        want_since_mono_ = mono;
        image_since_instruction_ = false;  // ground the scene as it is now, not before the task
        if (in_flight_) {
          generation_.fetch_add(1, std::memory_order_acq_rel);  // abandon the old episode's request
          log("pointact-vlm: episode %llu: the request for the previous episode is abandoned",
              static_cast<unsigned long long>(episode_id_));
        }
        log("pointact-vlm: episode %llu: \"%s\"", static_cast<unsigned long long>(episode_id_), task_.c_str());
      }
    }
    if (image_rd_.take(image_.get())) {
      if (image_->format == static_cast<std::uint8_t>(msgs::ImageFormat::kJpeg) && image_->data_length > 0 &&
          image_->data_length <= sizeof image_->data) {
        image_jpeg_.assign(reinterpret_cast<const char*>(image_->data), image_->data_length);
        image_stamp_ns_ = image_->stamp_ns;
        image_w_ = image_->width;
        image_h_ = image_->height;
        image_since_instruction_ = true;
      }
    }
    if (health_rd_.take(&health) && have_episode_ && health.grounding_request == episode_id_ && !in_flight_ &&
        !want_request_ && mono - last_request_end_mono_ >= cfg_.reground_interval_ns) {
      want_request_ = true;
      want_since_mono_ = mono;
      log("pointact-vlm: pointactd asks for a grounding of episode %llu again",
          static_cast<unsigned long long>(episode_id_));
    }
    if (want_request_ && !in_flight_ && (!image_since_instruction_ || image_stamp_ns_ == last_sent_stamp_ns_) &&
        mono - want_since_mono_ > 1'000'000'000 && (reasons_ & msgs::bit(msgs::VlmReason::kNoImage)) == 0) {
      reasons_ |= msgs::bit(msgs::VlmReason::kNoImage);
      detail_ = "no new VLM image for 1 s (pointactd's vlm_image.rate_hz 0, or no camera?)";
      log("pointact-vlm: %s", detail_.c_str());
    }
    // A newer image than the last one sent: asking again about the same picture gives the same answer.
    if (want_request_ && !in_flight_ && image_since_instruction_ && image_stamp_ns_ != last_sent_stamp_ns_) {
      reasons_ &= ~msgs::bit(msgs::VlmReason::kNoImage);
      last_sent_stamp_ns_ = image_stamp_ns_;
      Job job;
      job.generation = generation_.fetch_add(1, std::memory_order_acq_rel) + 1;
      job.episode_id = episode_id_;
      job.task = task_;
      job.jpeg = image_jpeg_;
      job.image_stamp_ns = image_stamp_ns_;
      job.width = image_w_;
      job.height = image_h_;
      {
        std::lock_guard<std::mutex> lock(mu_);
        job_ = std::move(job);
        job_ready_ = true;
        ++stats_.requests;
      }
      cv_.notify_one();
      in_flight_ = true;
      want_request_ = false;
    }
    bool have_result = false;
    Result r;
    {
      std::lock_guard<std::mutex> lock(mu_);
      if (result_ready_) {
        r = std::move(result_);
        result_ready_ = false;
        have_result = true;
      }
    }
    if (have_result) {
      in_flight_ = false;
      last_request_end_mono_ = mono;
      const bool current = r.job.generation == generation_.load(std::memory_order_acquire);
      if (r.last.cancelled || !current) {
        std::lock_guard<std::mutex> lock(mu_);
        ++stats_.cancelled;
      } else {
        reasons_ = r.reasons;
        detail_ = r.detail;
        last_answered_ = r.answered;
        last_http_status_ = r.last.status;
        last_latency_us_ = static_cast<std::uint32_t>(std::min<std::int64_t>(r.total_ns / 1000, UINT32_MAX));
        if (r.answered) {
          {
            std::lock_guard<std::mutex> lock(mu_);
            stats_.round_trip.add(r.total_ns);
          }
          if (!publish(r)) last_answered_ = false;
          log("pointact-vlm: episode %llu: answer for image %lld after %.0f ms (%d attempt%s)%s%s",
              static_cast<unsigned long long>(r.job.episode_id), static_cast<long long>(r.job.image_stamp_ns),
              static_cast<double>(r.total_ns) / 1e6, r.attempts, r.attempts == 1 ? "" : "s",
              detail_.empty() ? "" : ": ", detail_.c_str());
        } else {
          std::lock_guard<std::mutex> lock(mu_);
          ++stats_.failures;
          log("pointact-vlm: episode %llu: no grounding: %s", static_cast<unsigned long long>(r.job.episode_id),
              r.detail.c_str());
        }
      }
    }
    if (mono >= next_health) {
      next_health = mono + health_period;
      publish_health();
    }
    core::sleep_until_monotonic(core::monotonic_ns() + 5'000'000);
  }
}

}  // namespace pointact::vlm
