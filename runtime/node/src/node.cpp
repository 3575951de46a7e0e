#include "pointact/node/node.h"

#include <dds/dds.h>
#include <unistd.h>

#include <cstdarg>
#include <cstdio>
#include <cstring>
#include <thread>

#include "pointact/core/clock.h"
#include "pointact/core/latency_stats.h"
#include "pointact/core/triple_buffer.h"
#include "pointact/dds/endpoint.h"
#include "pointact/dds/participant.h"
#include "pointact/kernels/isa.h"
#include "pointact/msgs/msgs.h"
#include "pointact/sensors/jpeg_encoder.h"

namespace pointact::node {

namespace {

// Log lines go straight to stderr with write(2): formatting into a stack buffer allocates nothing.
void log_line(const char* fmt, ...) __attribute__((format(printf, 1, 2)));
void log_line(const char* fmt, ...) {
  char buf[512];
  va_list ap;
  va_start(ap, fmt);
  int n = std::vsnprintf(buf, sizeof buf - 1, fmt, ap);
  va_end(ap);
  if (n < 0) return;
  if (n > static_cast<int>(sizeof buf) - 2) n = static_cast<int>(sizeof buf) - 2;
  buf[n++] = '\n';
  const ssize_t w = ::write(2, buf, static_cast<std::size_t>(n));
  (void)w;
}

void reasons_to_text(std::uint32_t reasons, char* out, std::size_t cap) {
  std::size_t used = 0;
  out[0] = '\0';
  for (int b = 0; b < msgs::kNumReasons; ++b) {
    if ((reasons & (1u << b)) == 0) continue;
    const int n = std::snprintf(out + used, cap - used, "%s%s", used == 0 ? "" : ",", msgs::reason_name(b));
    if (n < 0 || used + static_cast<std::size_t>(n) >= cap) break;
    used += static_cast<std::size_t>(n);
  }
}

}  // namespace

struct Node::Impl {
  NodeConfig cfg;
  ThreadHook hook = nullptr;
  void* hook_ctx = nullptr;
  geometry::Calibration calib;
  dds::Participant participant;
  dds::Reader state_rd, instruction_rd, grounding_rd, features_rd;
  dds::Writer chunk_wr, health_wr, image_wr;
  std::unique_ptr<kernels::ThreadPool> pool;
  std::unique_ptr<pipeline::Pipeline> pipe;
  std::unique_ptr<sensors::DepthHistory> depth;
  std::unique_ptr<core::TripleBuffer<sensors::ColorFrame>> color;
  std::unique_ptr<sensors::SensorSource> source;
  core::TripleBuffer<pipeline::VlFeaturesFrame> features;
  core::TripleBuffer<msgs::ActionChunk> chunk_out;
  core::TripleBuffer<msgs::Health> health_out;
  std::atomic<std::uint32_t> publish_signal{0};
  std::atomic<bool> helpers_stop{false};
  // Control-thread samples (fixed-size pointact types: takes into them allocate nothing).
  msgs::RobotState state{};
  msgs::Instruction instruction{};
  msgs::Grounding grounding{};
  bool have_state = false, have_instruction = false, have_features = false;
  bool moved_last_tick = false;
  std::unique_ptr<msgs::VlFeatures> features_sample;     // ingest thread
  std::unique_ptr<msgs::CompressedImage> image_sample;   // VLM image thread
  NodeStats stats;
  core::LatencyStats tick_lat, motion_tick_lat, head_lat, non_head_lat;
  dds_entity_t ingest_ws = 0, ingest_guard = 0;

  void ingest_main();
  void publisher_main();
  void vlm_image_main();
  void control_loop(const std::atomic<bool>* stop);
  void signal_publisher() {
    publish_signal.fetch_add(1, std::memory_order_release);
    publish_signal.notify_one();
  }
  void call_hook(const char* role) {
    if (hook != nullptr) hook(role, hook_ctx);
  }
};

std::unique_ptr<Node> Node::create(const NodeConfig& cfg, std::string* error, std::string* summary, ThreadHook hook,
                                   void* hook_ctx) {
  std::unique_ptr<Node> node(new Node());
  node->impl_ = std::make_unique<Impl>();
  Impl& m = *node->impl_;
  m.cfg = cfg;
  m.hook = hook;
  m.hook_ctx = hook_ctx;
  std::string lines;
  auto say = [&lines](const std::string& s) { lines += s + "\n"; };

  *error = geometry::load_calibration(cfg.calibration_path, &m.calib);
  if (!error->empty()) return nullptr;
  const geometry::Intrinsics& k = m.calib.color;
  const auto t = m.calib.T_base_cam.translation();
  char buf[256];
  std::snprintf(buf, sizeof buf, "calibration: %s, %dx%d, fx %.1f fy %.1f, T_base_cam t = (%.3f, %.3f, %.3f) m (%s)",
                cfg.calibration_path.c_str(), k.width, k.height, k.fx, k.fy, t.x(), t.y(), t.z(),
                m.calib.base_extrinsic.method.c_str());
  say(buf);

  const kernels::IsaChoice isa = kernels::choose_isa_from_env();
  if (isa.error != nullptr) {
    *error = isa.error;
    return nullptr;
  }
  pipeline::Normalization norm;
  *error = pipeline::load_normalization(cfg.model_path, &norm);
  if (!error->empty()) return nullptr;
  const auto precision = cfg.precision == "fp32" ? models::Precision::kFp32 : models::Precision::kInt8;
  auto head = models::Gr00tHead::load(cfg.model_path, -1, isa.isa, cfg.max_vl_tokens, cfg.threads, error, precision);
  if (!head) return nullptr;
  const models::Gr00tHeadDims d = head->dims();
  std::snprintf(buf, sizeof buf,
                "model: %s, %s on %s, %d threads: %d blocks x %d wide, horizon %d, VL width %d (up to %d tokens), "
                "spatial MLP hidden %d; weights %.1f MB, arena %.1f MB",
                cfg.model_path.c_str(), cfg.precision.c_str(), kernels::isa_name(isa.isa), cfg.threads, d.layers,
                d.hidden, d.horizon, d.vl_width, d.max_vl_tokens, d.spatial_hidden, head->weight_bytes() / 1e6,
                head->activation_bytes() / 1e6);
  say(buf);
  m.pool = std::make_unique<kernels::ThreadPool>(cfg.threads);
  m.pipe = pipeline::Pipeline::create(cfg.pipeline, m.calib, std::move(head), norm, m.pool.get(), error);
  if (!m.pipe) return nullptr;

  for (int i = 0; i < 3; ++i) pipeline::reserve_vl_frame(cfg.max_vl_tokens, d.vl_width, &m.features.slot(i));
  m.depth = std::make_unique<sensors::DepthHistory>(cfg.depth_history_frames, k.width, k.height);
  m.color = std::make_unique<core::TripleBuffer<sensors::ColorFrame>>();
  for (int i = 0; i < 3; ++i) m.color->slot(i).rgb.assign(static_cast<std::size_t>(k.width) * k.height * 3, 0);
  m.features_sample = std::make_unique<msgs::VlFeatures>();
  m.image_sample = std::make_unique<msgs::CompressedImage>();
  std::memset(m.features_sample.get(), 0, sizeof(msgs::VlFeatures));
  std::memset(m.image_sample.get(), 0, sizeof(msgs::CompressedImage));

  if (!m.participant.create(cfg.dds, error)) return nullptr;
  const dds_entity_t pp = m.participant.handle();
  using dds::TopicKind;
  if (!m.state_rd.create(pp, &pointact_msgs_msg_dds__RobotState__desc, msgs::kRobotStateTopic, TopicKind::kRobotState, error) ||
      !m.instruction_rd.create(pp, &pointact_msgs_msg_dds__Instruction__desc, msgs::kInstructionTopic, TopicKind::kInstruction, error) ||
      !m.grounding_rd.create(pp, &pointact_msgs_msg_dds__Grounding__desc, msgs::kGroundingTopic, TopicKind::kGrounding, error) ||
      !m.features_rd.create(pp, &pointact_msgs_msg_dds__VlFeatures__desc, msgs::kVlFeaturesTopic, TopicKind::kVlFeatures, error) ||
      !m.chunk_wr.create(pp, &pointact_msgs_msg_dds__ActionChunk__desc, msgs::kActionChunkTopic, TopicKind::kActionChunk, error) ||
      !m.health_wr.create(pp, &pointact_msgs_msg_dds__Health__desc, msgs::kHealthTopic, TopicKind::kHealth, error) ||
      !m.image_wr.create(pp, &pointact_msgs_msg_dds__CompressedImage__desc, msgs::kVlmImageTopic, TopicKind::kVlmImage, error)) {
    return nullptr;
  }
  std::snprintf(buf, sizeof buf, "dds: domain %d, profile %s", cfg.dds.domain_id, cfg.dds.profile.c_str());
  say(buf);

  if (cfg.sensor_source == "replay") {
    m.source = sensors::make_replay_source(cfg.replay, k, error);
  } else if (cfg.sensor_source == "dds_camera") {
    m.source = sensors::make_dds_camera_source(cfg.dds_camera, static_cast<int>(pp), k, error);
  }
  if (cfg.sensor_source != "none" && !m.source) return nullptr;
  say("sensor: " + (m.source ? m.source->describe() : std::string("none (no depth: every grounding is rejected)")));
  std::snprintf(buf, sizeof buf, "control: %s at %.1f Hz, on blocked ticks %s; limits state %.0f ms, features %.0f ms",
                cfg.control_mode.c_str(), cfg.rate_hz, cfg.publish_hold ? "a hold chunk" : "no chunk",
                cfg.pipeline.state_max_age_ns / 1e6, cfg.pipeline.features_max_age_ns / 1e6);
  say(buf);
  if (summary != nullptr) *summary = lines;
  return node;
}

Node::~Node() = default;

const NodeStats& Node::stats() const { return impl_->stats; }

void Node::latency_us(double p, double* tick_us, double* motion_tick_us, double* head_us, double* non_head_us) const {
  *non_head_us = impl_->non_head_lat.percentile(p) / 1e3;
  *tick_us = impl_->tick_lat.percentile(p) / 1e3;
  *motion_tick_us = impl_->motion_tick_lat.percentile(p) / 1e3;
  *head_us = impl_->head_lat.percentile(p) / 1e3;
}

void Node::Impl::ingest_main() {
  call_hook("ingest");
  std::uint64_t sample_id = 0;
  const int width = pipe->head().dims().vl_width;
  while (!helpers_stop.load(std::memory_order_acquire)) {
    dds_attach_t xs[2];
    const dds_return_t n = dds_waitset_wait(ingest_ws, xs, 2, DDS_MSECS(100));
    if (n < 0) break;
    while (features_rd.take(features_sample.get())) {
      pipeline::convert_vl_features(*features_sample, width, cfg.max_vl_tokens, ++sample_id, &features.back());
      features.publish();
      stats.features_received.fetch_add(1, std::memory_order_relaxed);
    }
  }
}

void Node::Impl::publisher_main() {
  call_hook("publisher");
  // Starts from 0, not the current count: a signal sent before this thread ran is not lost.
  std::uint32_t seen = 0;
  for (bool last = false; !last;) {
    publish_signal.wait(seen, std::memory_order_acquire);
    seen = publish_signal.load(std::memory_order_acquire);
    last = helpers_stop.load(std::memory_order_acquire);  // after stop: one final drain (the closing hold)
    if (chunk_out.update()) {
      const dds_return_t rc = chunk_wr.write(&chunk_out.front());
      if (rc != DDS_RETCODE_OK) log_line("pointactd: writing action_chunk failed: %s", dds_strretcode(rc));
    }
    if (health_out.update()) health_wr.write(&health_out.front());
  }
}

void Node::Impl::vlm_image_main() {
  call_hook("vlm_image");
  if (cfg.vlm_image_rate_hz <= 0) return;
  const auto period = static_cast<std::int64_t>(1e9 / cfg.vlm_image_rate_hz);
  std::int64_t next = core::monotonic_ns();
  std::string err;
  while (!helpers_stop.load(std::memory_order_acquire)) {
    next += period;
    while (!helpers_stop.load(std::memory_order_acquire) && core::monotonic_ns() < next) {
      core::sleep_until_monotonic(std::min(next, core::monotonic_ns() + 20'000'000));
    }
    if (!color->update()) continue;  // no new frame since the last image
    const sensors::ColorFrame& f = color->front();
    msgs::CompressedImage& img = *image_sample;
    const std::size_t n = sensors::encode_jpeg(f.rgb.data(), f.width, f.height, cfg.jpeg_quality, img.data,
                                               sizeof img.data, &err);
    if (n == 0) {
      log_line("pointactd: VLM image not sent: %s", err.c_str());
      continue;
    }
    img.stamp_ns = f.stamp_ns;  // the stamp a grounding will refer back to
    img.width = static_cast<std::uint32_t>(f.width);
    img.height = static_cast<std::uint32_t>(f.height);
    img.format = pointact_msgs_msg_CompressedImage_Constants_FORMAT_JPEG;
    img.data_length = static_cast<std::uint32_t>(n);
    image_wr.write(&img);
    stats.vlm_images.fetch_add(1, std::memory_order_relaxed);
  }
}

void Node::Impl::control_loop(const std::atomic<bool>* stop) {
  call_hook("control");
  const bool fixed = cfg.control_mode == "fixed_rate";
  const auto period = static_cast<std::int64_t>(1e9 / cfg.rate_hz);
  const auto health_period = static_cast<std::int64_t>(1e9 / cfg.health_rate_hz);
  std::int64_t next_tick = core::monotonic_ns(), next_health = next_tick;
  std::uint32_t last_blocking = 0xFFFFFFFFu;
  std::uint8_t last_subgoal = 0;
  std::uint64_t last_episode = 0, last_seq = 0;
  pipeline::TickReport rep;
  msgs::ActionChunk* chunk = &chunk_out.back();
  char text[160];
  while (!stop->load(std::memory_order_acquire)) {
    const std::int64_t now = core::now_ns();
    if (state_rd.take(&state)) have_state = true;
    if (instruction_rd.take(&instruction)) have_instruction = true;
    const bool new_grounding = grounding_rd.take(&grounding);
    if (features.update()) have_features = true;
    const pipeline::VlFeaturesFrame* f = have_features ? &features.front() : nullptr;

    pipeline::TickInputs in;
    in.now_ns = now;
    in.state = have_state ? &state : nullptr;
    in.instruction = have_instruction ? &instruction : nullptr;
    in.new_grounding = new_grounding ? &grounding : nullptr;
    in.features = f;
    in.depth = source ? depth.get() : nullptr;
    const bool motion = pipe->tick(in, chunk, &rep);
    stats.ticks.fetch_add(1, std::memory_order_relaxed);
    stats.last_reasons.store(rep.reasons, std::memory_order_relaxed);
    tick_lat.add(rep.timing.total_ns);
    if (motion) {
      motion_tick_lat.add(rep.timing.total_ns);
      head_lat.add(rep.timing.head_ns);
      non_head_lat.add(rep.timing.total_ns - rep.timing.head_ns);
    }
    // A hold goes out on every blocked tick with on_blocked: hold, and always once when motion stops,
    // so the arm's newest command is never a motion chunk computed from inputs that are now bad.
    const bool stopped_moving = !motion && moved_last_tick;
    moved_last_tick = motion;
    if (motion || cfg.publish_hold || stopped_moving) {
      const std::uint64_t seq = chunk->seq;
      last_seq = seq;
      const double d0 = chunk->displacement_m[0], d1 = chunk->displacement_m[1], d2 = chunk->displacement_m[2];
      if (cfg.log_ticks && motion) {
        log_line("pointactd: chunk %llu: head %.2f ms, tick %.2f ms, d = (%.3f, %.3f, %.3f) m",
                 static_cast<unsigned long long>(seq), rep.timing.head_ns / 1e6, rep.timing.total_ns / 1e6, d0, d1, d2);
      }
      chunk->publish_stamp_ns = core::now_ns();
      chunk_out.publish();
      chunk = &chunk_out.back();
      stats.chunks.fetch_add(1, std::memory_order_relaxed);
      if (motion) stats.motion_chunks.fetch_add(1, std::memory_order_relaxed);
      signal_publisher();
    }

    // Transitions are logged once, not per tick.
    if (in.new_grounding != nullptr) {
      if (rep.grounding_accepted) {
        stats.groundings_accepted.fetch_add(1, std::memory_order_relaxed);
        const double* a = pipe->target_point_m();
        const double* b = pipe->placement_point_m();
        log_line("pointactd: grounding accepted (episode %llu): target (%.3f, %.3f, %.3f) m, placement (%.3f, %.3f, %.3f) m",
                 static_cast<unsigned long long>(pipe->episode_id()), a[0], a[1], a[2], b[0], b[1], b[2]);
      } else {
        stats.groundings_rejected.fetch_add(1, std::memory_order_relaxed);
      }
    }
    if (pipe->episode_id() != last_episode) {
      last_episode = pipe->episode_id();
      log_line("pointactd: episode %llu: sub-goal reach_target", static_cast<unsigned long long>(last_episode));
    }
    const auto sg = static_cast<std::uint8_t>(pipe->subgoal());
    if (rep.subgoal_switched || sg != last_subgoal) {
      if (rep.subgoal_switched) stats.subgoal_switches.fetch_add(1, std::memory_order_relaxed);
      log_line("pointactd: episode %llu: sub-goal %s", static_cast<unsigned long long>(pipe->episode_id()),
               pipeline::to_string(pipe->subgoal()));
      last_subgoal = sg;
    }
    if (rep.blocking != last_blocking) {
      if (rep.blocking != 0) {
        reasons_to_text(rep.blocking, text, sizeof text);
        log_line("pointactd: no motion [%s]: %s", text, rep.detail);
      } else {
        log_line("pointactd: moving (sub-goal %s)", pipeline::to_string(pipe->subgoal()));
      }
      last_blocking = rep.blocking;
    }

    const std::int64_t mono = core::monotonic_ns();
    if (mono >= next_health) {
      next_health = mono + health_period;
      msgs::Health& h = health_out.back();
      h.stamp_ns = core::now_ns();
      h.reasons = rep.reasons;
      h.state = (rep.blocking & pointact_msgs_msg_Health_Constants_REASON_HEAD_FAILED) != 0 ? pointact_msgs_msg_Health_Constants_STATE_FAULT
                : rep.blocking != 0 ? pointact_msgs_msg_Health_Constants_STATE_HOLDING
                : rep.reasons != 0  ? pointact_msgs_msg_Health_Constants_STATE_DEGRADED
                                    : pointact_msgs_msg_Health_Constants_STATE_OK;
      h.state_age_ns = have_state ? now - state.stamp_ns : -1;
      h.features_age_ns = f != nullptr ? now - f->stamp_ns : -1;
      h.grounding_age_ns = pipe->has_targets() ? now - pipe->grounding_stamp_ns() : -1;
      h.depth_age_ns = depth && depth->newest_stamp_ns() != 0 ? now - depth->newest_stamp_ns() : -1;
      h.episode_id = pipe->episode_id();
      h.subgoal = sg;
      h.ticks = stats.ticks.load(std::memory_order_relaxed);
      h.chunks_published = stats.chunks.load(std::memory_order_relaxed);
      h.rejected_inputs = pipe->rejected_inputs();
      h.tick_latency_p50_us = static_cast<std::uint32_t>(tick_lat.percentile(50) / 1000);
      h.tick_latency_p99_us = static_cast<std::uint32_t>(tick_lat.percentile(99) / 1000);
      h.head_latency_p50_us = static_cast<std::uint32_t>(head_lat.percentile(50) / 1000);
      h.head_latency_p99_us = static_cast<std::uint32_t>(head_lat.percentile(99) / 1000);
      msgs::set_text(h.detail, sizeof h.detail, rep.detail);
      health_out.publish();
      signal_publisher();
    }

    if (fixed || !motion) {
      // Fixed rate: keep the grid (a late tick is not made up). Back-to-back but blocked: wait a period
      // rather than spin on missing inputs.
      next_tick += period;
      const std::int64_t now_mono = core::monotonic_ns();
      if (next_tick < now_mono) next_tick = now_mono;
      while (!stop->load(std::memory_order_acquire) && core::monotonic_ns() < next_tick) {
        core::sleep_until_monotonic(std::min(next_tick, core::monotonic_ns() + 20'000'000));
      }
    } else {
      next_tick = core::monotonic_ns();
    }
  }
  // Shutting down: leave a hold as the arm's newest command.
  msgs::ActionChunk& last = chunk_out.back();
  last = msgs::ActionChunk{};
  last.seq = last_seq + 1;  // the pipeline's next seq: no tick follows
  last.kind = pointact_msgs_msg_ActionChunk_Constants_KIND_HOLD;
  last.episode_id = pipe->episode_id();
  last.publish_stamp_ns = core::now_ns();
  chunk_out.publish();
}

int Node::run(const std::atomic<bool>* stop) {
  Impl& m = *impl_;
  if (m.hook != nullptr) {
    m.pool->run_on_each([](void* ctx, int, int thread) {
      auto* impl = static_cast<Impl*>(ctx);
      if (thread != 0) impl->call_hook("kernel");  // thread 0 is the caller (the control thread)
    }, &m);
  }
  std::string err;
  if (m.source && !m.source->start({m.depth.get(), m.color.get()}, &err)) {
    log_line("pointactd: sensor source: %s", err.c_str());
    return 1;
  }
  m.ingest_ws = dds_create_waitset(m.participant.handle());
  m.ingest_guard = dds_create_guardcondition(m.participant.handle());
  dds_waitset_attach(m.ingest_ws, m.ingest_guard, 0);
  // The same mask as Reader::take: an unread "writer gone" notification must not keep the waitset
  // triggered while the take ignores it (a busy loop until the backbone returns).
  const dds_entity_t rc = dds_create_readcondition(m.features_rd.handle(), dds::kTakeMask);
  dds_waitset_attach(m.ingest_ws, rc, 1);
  m.helpers_stop = false;
  std::thread ingest([&m] { m.ingest_main(); });
  std::thread publisher([&m] { m.publisher_main(); });
  std::thread images([&m] { m.vlm_image_main(); });

  // Real-time settings after the helper threads exist (they must not inherit SCHED_FIFO or the pinning),
  // for the control thread and the kernel workers it waits on (same priority: no inversion).
  for (const std::string& w : core::apply_realtime(m.cfg.realtime)) log_line("pointactd: warning: %s", w.c_str());
  if (m.cfg.realtime.sched_fifo_priority > 0 || !m.cfg.realtime.cpus.empty()) {
    m.pool->run_on_each([](void* ctx, int, int thread) {
      if (thread == 0) return;
      core::RealtimeSettings s = static_cast<Impl*>(ctx)->cfg.realtime;
      s.lock_memory = false;
      for (const std::string& w : core::apply_realtime(s)) log_line("pointactd: warning: kernel worker %d: %s", thread, w.c_str());
    }, &m);
  }

  m.control_loop(stop);

  m.helpers_stop = true;
  dds_set_guardcondition(m.ingest_guard, true);
  m.signal_publisher();
  ingest.join();
  publisher.join();
  images.join();
  if (m.source) m.source->stop();
  dds_delete(m.ingest_ws);
  dds_delete(m.ingest_guard);
  m.ingest_ws = m.ingest_guard = 0;
  return 0;
}

}  // namespace pointact::node
