#include "pointact/node/node.h"

#include <dds/dds.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstring>
#include <thread>

#include "log_line.h"
#include "msg_convert.h"
#include "pointact/core/clock.h"
#include "pointact/core/latency_stats.h"
#include "pointact/core/triple_buffer.h"
#include "pointact/dds/endpoint.h"
#include "pointact/dds/participant.h"
#include "pointact/dds/waitset.h"
#include "pointact/kernels/isa.h"
#include "pointact/msgs/msgs.h"
#include "pointact/sensors/jpeg_encoder.h"
#include "rate_pacer.h"
#include "transition_log.h"

namespace pointact::node {

struct Node::Impl {
  NodeConfig cfg;
  ThreadHook hook = nullptr;
  void* hook_ctx = nullptr;
  geometry::Calibration calib;
  dds::Participant participant;
  dds::Reader<msgs::RobotState> state_rd;
  dds::Reader<msgs::Instruction> instruction_rd;
  dds::Reader<msgs::Grounding> grounding_rd;
  dds::Reader<msgs::VlFeatures> features_rd;
  dds::Reader<msgs::PrefixKv> prefix_rd;  // π0.5 models: the backbone's KV cache instead of VL tokens
  dds::Writer<msgs::ActionChunk> chunk_wr;
  dds::Writer<msgs::Health> health_wr;
  dds::Writer<msgs::CompressedImage> image_wr;
  dds::WaitSet ingest_ws;
  core::Clock clock = core::system_clock();
  // control.mode lockstep (simulation): ticks come from sim_tick samples, and so does the time.
  bool lockstep = false;
  dds::Reader<msgs::SimTick> sim_tick_rd;
  msgs::SimTick sim_tick{};
  std::atomic<std::int64_t> sim_now_ns{0};
  std::unique_ptr<kernels::ThreadPool> pool;
  std::unique_ptr<pipeline::Pipeline> pipe;
  std::unique_ptr<sensors::DepthHistory> depth;
  std::unique_ptr<core::TripleBuffer<sensors::ColorFrame>> color;
  std::unique_ptr<sensors::SensorSource> source;
  core::TripleBuffer<pipeline::VlFeaturesFrame> features;
  core::TripleBuffer<pipeline::PrefixKvFrame> prefix;
  pipeline::PrefixKvAssembly prefix_assembly;  // ingest thread
  bool pi05 = false;
  core::TripleBuffer<msgs::ActionChunk> chunk_out;
  core::TripleBuffer<msgs::Health> health_out;
  std::atomic<std::uint32_t> publish_signal{0};
  std::atomic<bool> helpers_stop{false};
  // Control-thread samples (fixed-size pointact types: takes into them allocate nothing).
  msgs::RobotState state_msg{};
  msgs::Instruction instruction_msg{};
  msgs::Grounding grounding_msg{};
  pipeline::RobotState state{};
  pipeline::Instruction instruction{};
  pipeline::Grounding grounding{};
  pipeline::TickReport report{};
  bool have_state = false, have_instruction = false, have_features = false, have_prefix = false;
  std::unique_ptr<msgs::VlFeatures> features_sample;    // ingest thread
  std::unique_ptr<msgs::PrefixKv> prefix_sample;        // ingest thread
  std::unique_ptr<msgs::CompressedImage> image_sample;  // VLM image thread
  NodeStats stats;
  core::LatencyStats tick_lat, motion_tick_lat, head_lat, non_head_lat;

  Status open_dds();
  void ingest_main();
  void publisher_main();
  void vlm_image_main();
  void control_loop(const std::atomic<bool>* stop);
  void take_inputs(pipeline::TickInputs* in);
  bool lockstep_inputs(const std::atomic<bool>* stop, pipeline::TickInputs* in);
  bool lockstep_inputs_in() const;
  void record(const pipeline::TickReport& r);
  void publish_health(const pipeline::TickReport& r);
  void signal_publisher() {
    publish_signal.fetch_add(1, std::memory_order_release);
    publish_signal.notify_one();
  }
  void call_hook(const char* role) {
    if (hook != nullptr) hook(role, hook_ctx);
  }
};

Status Node::Impl::open_dds() {
  POINTACT_RETURN_IF_ERROR(participant.create(cfg.dds));
  const dds_entity_t pp = participant.handle();
  POINTACT_RETURN_IF_ERROR(state_rd.create(pp));
  POINTACT_RETURN_IF_ERROR(instruction_rd.create(pp));
  POINTACT_RETURN_IF_ERROR(grounding_rd.create(pp));
  // The backbone input the model consumes: VL tokens (GR00T) or per-layer prefix K/V (π0.5).
  if (pi05) {
    POINTACT_RETURN_IF_ERROR(prefix_rd.create(pp));
  } else {
    POINTACT_RETURN_IF_ERROR(features_rd.create(pp));
  }
  POINTACT_RETURN_IF_ERROR(chunk_wr.create(pp, dds::LivenessQos{cfg.chunk_deadline_ns, cfg.liveliness_lease_ns}));
  POINTACT_RETURN_IF_ERROR(health_wr.create(pp));
  POINTACT_RETURN_IF_ERROR(image_wr.create(pp));
  POINTACT_RETURN_IF_ERROR(ingest_ws.create(pp));
  if (lockstep) POINTACT_RETURN_IF_ERROR(sim_tick_rd.create(pp));
  return pi05 ? ingest_ws.attach(prefix_rd) : ingest_ws.attach(features_rd);
}

Status Node::create(const NodeConfig& cfg, std::unique_ptr<Node>* out, std::string* summary, ThreadHook hook,
                    void* hook_ctx) {
  std::unique_ptr<Node> node(new Node());
  node->impl_ = std::make_unique<Impl>();
  Impl& m = *node->impl_;
  m.cfg = cfg;
  m.hook = hook;
  m.hook_ctx = hook_ctx;
  std::string lines;
  auto say = [&lines](const std::string& s) { lines += s + "\n"; };

  POINTACT_RETURN_IF_ERROR(geometry::load_calibration(cfg.calibration_path, &m.calib));
  const geometry::Intrinsics& k = m.calib.color;
  const auto t = m.calib.T_base_cam.translation();
  char buf[256];
  std::snprintf(buf, sizeof buf, "calibration: %s, %dx%d, fx %.1f fy %.1f, T_base_cam t = (%.3f, %.3f, %.3f) m (%s)",
                cfg.calibration_path.c_str(), k.width, k.height, k.fx, k.fy, t.x(), t.y(), t.z(),
                m.calib.base_extrinsic.method.c_str());
  say(buf);

  const kernels::IsaChoice isa = kernels::choose_isa_from_env();
  if (isa.error != nullptr) return Status::error(StatusCode::kInvalidArgument, "%s", isa.error);
  // The device model is opened once: the head and the statistics come from the same parsed file.
  models::DeviceModel model;
  POINTACT_RETURN_IF_ERROR(models::open_device_model(cfg.model_path, &model));
  const auto precision = cfg.precision == "fp32" ? models::Precision::kFp32 : models::Precision::kInt8;
  m.pool = std::make_unique<kernels::ThreadPool>(cfg.threads);
  if (cfg.control_mode == "lockstep") {
    // Whoever publishes sim_tick owns the clock and the ticks: never on a robot's network.
    if (cfg.dds.security.enabled() || cfg.dds.profile != "loopback") {
      return Status::error(StatusCode::kInvalidArgument,
                           "control.mode lockstep (simulation) runs only on dds.profile loopback without dds.security");
    }
    m.lockstep = true;
    m.clock.ctx = &m;
    m.clock.now_fn = [](void* ctx) { return static_cast<Impl*>(ctx)->sim_now_ns.load(std::memory_order_acquire); };
    m.clock.monotonic_fn = [](void*) { return core::monotonic_ns(); };  // stage timing stays real
    say("control: LOCKSTEP (simulation): one tick per rt/pointact/sim_tick sample, at its simulated time");
  }
  m.pi05 = model.info.architecture == models::kArchitecturePi05;
  if (m.pi05) {
    std::unique_ptr<models::Pi05Head> head;
    POINTACT_RETURN_IF_ERROR(
        models::Pi05Head::load(model, isa.isa, cfg.max_prefix_tokens, cfg.threads, precision, &head));
    const models::Pi05HeadDims d = head->dims();
    // One layer's K and V (bf16 or f16) must fit one PrefixKv sample, or every observation is refused.
    const std::size_t layer_bytes = 2ull * 2 * static_cast<std::size_t>(d.max_prefix_tokens) * d.kv_heads * d.head_dim;
    if (layer_bytes > sizeof(msgs::PrefixKv::data) ||
        static_cast<std::size_t>(d.max_prefix_tokens) > msgs::kPrefixMaxTokens) {
      return Status::error(StatusCode::kInvalidArgument,
                           "model.max_prefix_tokens %d: K and V of that many tokens (%zu B per layer, KV width %d) "
                           "exceed one prefix_kv sample (%zu B, at most %zu tokens)",
                           d.max_prefix_tokens, layer_bytes, d.kv_heads * d.head_dim, sizeof(msgs::PrefixKv::data),
                           msgs::kPrefixMaxTokens);
    }
    std::snprintf(buf, sizeof buf,
                  "model: %s, %s on %s, %d threads: pi0.5 expert, %d layers x %d wide, %d heads x %d (%d KV), horizon "
                  "%d, prefix up to %d tokens, spatial MLP hidden %d (%s); weights %.1f MB, arena %.1f MB",
                  cfg.model_path.c_str(), cfg.precision.c_str(), kernels::isa_name(isa.isa), cfg.threads, d.depth,
                  d.width, d.heads, d.head_dim, d.kv_heads, d.horizon, d.max_prefix_tokens, d.spatial_hidden,
                  head->injection().c_str(), static_cast<double>(head->weight_bytes()) / 1e6,
                  static_cast<double>(head->activation_bytes()) / 1e6);
    say(buf);
    POINTACT_RETURN_IF_ERROR(pipeline::Pipeline::create(cfg.pipeline, m.calib, std::move(head),
                                                        model.info.normalization, m.pool.get(), m.clock, &m.pipe));
    for (int i = 0; i < 3; ++i) pipeline::reserve_prefix_frame(m.pipe->prefix_shape(), &m.prefix.slot(i));
    m.prefix_sample = std::make_unique<msgs::PrefixKv>();
    std::memset(m.prefix_sample.get(), 0, sizeof(msgs::PrefixKv));
  } else {
    std::unique_ptr<models::Gr00tHead> head;
    POINTACT_RETURN_IF_ERROR(models::Gr00tHead::load(model, isa.isa, cfg.max_vl_tokens, cfg.threads, precision, &head));
    const models::Gr00tHeadDims d = head->dims();
    std::snprintf(buf, sizeof buf,
                  "model: %s, %s on %s, %d threads: %d blocks x %d wide, horizon %d, VL width %d (up to %d tokens), "
                  "spatial MLP hidden %d; weights %.1f MB, arena %.1f MB",
                  cfg.model_path.c_str(), cfg.precision.c_str(), kernels::isa_name(isa.isa), cfg.threads, d.layers,
                  d.hidden, d.horizon, d.vl_width, d.max_vl_tokens, d.spatial_hidden,
                  static_cast<double>(head->weight_bytes()) / 1e6, static_cast<double>(head->activation_bytes()) / 1e6);
    say(buf);
    if (d.spatial_hidden == 0 && cfg.pipeline.allow_no_spatial_mlp) {
      say("model: WITHOUT a spatial MLP (model.allow_no_spatial_mlp): the head ignores d, a baseline for comparison");
    }
    POINTACT_RETURN_IF_ERROR(pipeline::Pipeline::create(cfg.pipeline, m.calib, std::move(head),
                                                        model.info.normalization, m.pool.get(), m.clock, &m.pipe));
    for (int i = 0; i < 3; ++i) pipeline::reserve_vl_frame(cfg.max_vl_tokens, d.vl_width, &m.features.slot(i));
    m.features_sample = std::make_unique<msgs::VlFeatures>();
    std::memset(m.features_sample.get(), 0, sizeof(msgs::VlFeatures));
  }
  m.depth = std::make_unique<sensors::DepthHistory>(cfg.depth_history_frames, k.width, k.height);
  m.color = std::make_unique<core::TripleBuffer<sensors::ColorFrame>>();
  for (int i = 0; i < 3; ++i) m.color->slot(i).rgb.assign(static_cast<std::size_t>(k.width) * k.height * 3, 0);
  m.image_sample = std::make_unique<msgs::CompressedImage>();
  std::memset(m.image_sample.get(), 0, sizeof(msgs::CompressedImage));

  POINTACT_RETURN_IF_ERROR(m.open_dds());
  if (m.participant.loopback_sockets() > 0) {
    std::snprintf(buf, sizeof buf, "dds: domain %d, profile loopback (%d receive sockets bound to lo)",
                  cfg.dds.domain_id, m.participant.loopback_sockets());
  } else {
    std::snprintf(buf, sizeof buf, "dds: domain %d, profile %s", cfg.dds.domain_id, cfg.dds.profile.c_str());
  }
  say(buf);

  if (cfg.sensor_source == "replay") {
    POINTACT_RETURN_IF_ERROR(sensors::make_replay_source(cfg.replay, k, &m.source));
  } else if (cfg.sensor_source == "dds_camera") {
    POINTACT_RETURN_IF_ERROR(
        dds_camera::make_dds_camera_source(cfg.dds_camera, static_cast<int>(m.participant.handle()), k, &m.source));
  }
  say("sensor: " + (m.source ? m.source->describe() : std::string("none (no depth: every grounding is rejected)")));
  std::snprintf(buf, sizeof buf, "control: %s at %.1f Hz, on blocked ticks %s; limits state %.0f ms, features %.0f ms",
                cfg.control_mode.c_str(), cfg.rate_hz, cfg.pipeline.hold_on_blocked ? "a hold chunk" : "no chunk",
                static_cast<double>(cfg.pipeline.state_max_age_ns) / 1e6,
                static_cast<double>(cfg.pipeline.features_max_age_ns) / 1e6);
  say(buf);
  if (summary != nullptr) *summary = lines;
  *out = std::move(node);
  return Status::ok();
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
  constexpr std::int64_t kWaitNs = 100'000'000;
  std::uint64_t sample_id = 0;
  const int width = pi05 ? 0 : pipe->head().dims().vl_width;
  const pipeline::PrefixKvShape shape = pi05 ? pipe->prefix_shape() : pipeline::PrefixKvShape{};
  while (!helpers_stop.load(std::memory_order_acquire)) {
    if (ingest_ws.wait(kWaitNs) == dds::WaitSet::Woke::kError) {
      log_line("pointactd: VL feature wait-set failed: ingest stopped (features will go stale: no motion)");
      break;
    }
    // π0.5: one sample per layer; an observation is published once all its layers are in (or one is bad).
    while (pi05 && prefix_rd.take(prefix_sample.get())) {
      if (pipeline::add_prefix_layer(view_of(*prefix_sample), shape, sample_id + 1, &prefix_assembly, &prefix.back())) {
        ++sample_id;
        const bool whole = prefix.back().valid;
        prefix.publish();
        if (whole) prefix_assembly = pipeline::PrefixKvAssembly{};  // a refused observation stays ignored
        stats.features_received.fetch_add(1, std::memory_order_relaxed);
      }
    }
    while (!pi05 && features_rd.take(features_sample.get())) {
      pipeline::convert_vl_features(view_of(*features_sample), width, cfg.max_vl_tokens, ++sample_id, &features.back());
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
      const Status st = chunk_wr.write(chunk_out.front());
      if (st.is_ok()) {
        stats.chunks_written.fetch_add(1, std::memory_order_relaxed);
      } else {
        log_line("pointactd: %s", st.message());
      }
    }
    if (health_out.update()) (void)health_wr.write(health_out.front());  // best effort: the next one follows
  }
}

void Node::Impl::vlm_image_main() {
  call_hook("vlm_image");
  if (cfg.vlm_image_rate_hz <= 0) return;
  const auto period = static_cast<std::int64_t>(1e9 / cfg.vlm_image_rate_hz);
  std::int64_t next = core::monotonic_ns();
  while (!helpers_stop.load(std::memory_order_acquire)) {
    next += period;
    while (!helpers_stop.load(std::memory_order_acquire) && core::monotonic_ns() < next) {
      core::sleep_until_monotonic(std::min(next, core::monotonic_ns() + 20'000'000));
    }
    if (!color->update()) continue;  // no new frame since the last image
    const sensors::ColorFrame& f = color->front();
    msgs::CompressedImage& img = *image_sample;
    std::size_t n = 0;
    const Status encoded =
        sensors::encode_jpeg(f.rgb.data(), f.width, f.height, cfg.jpeg_quality, img.data, sizeof img.data, &n);
    if (!encoded.is_ok()) {
      log_line("pointactd: VLM image not sent: %s", encoded.message());
      continue;
    }
    img.stamp_ns = f.stamp_ns;  // the stamp a grounding will refer back to
    img.width = static_cast<std::uint32_t>(f.width);
    img.height = static_cast<std::uint32_t>(f.height);
    img.format = static_cast<std::uint8_t>(msgs::ImageFormat::kJpeg);
    img.data_length = static_cast<std::uint32_t>(n);
    const Status st = image_wr.write(img);
    if (st.is_ok()) stats.vlm_images.fetch_add(1, std::memory_order_relaxed);
  }
}

void Node::Impl::take_inputs(pipeline::TickInputs* in) {
  if (state_rd.take(&state_msg)) {
    from_msg(state_msg, &state);
    have_state = true;
  }
  if (instruction_rd.take(&instruction_msg)) {
    from_msg(instruction_msg, &instruction);
    have_instruction = true;
  }
  const bool new_grounding = grounding_rd.take(&grounding_msg);
  if (new_grounding) from_msg(grounding_msg, &grounding);
  if (features.update()) have_features = true;
  if (prefix.update()) have_prefix = true;
  in->state = have_state ? &state : nullptr;
  in->instruction = have_instruction ? &instruction : nullptr;
  in->new_grounding = new_grounding ? &grounding : nullptr;
  in->features = have_features ? &features.front() : nullptr;
  in->prefix = have_prefix ? &prefix.front() : nullptr;
  in->depth = source ? depth.get() : nullptr;
}

bool Node::Impl::lockstep_inputs_in() const {
  const msgs::SimTick& t = sim_tick;
  if (t.state_stamp_ns > 0 && (!have_state || state.stamp_ns < t.state_stamp_ns)) return false;
  if (t.features_stamp_ns > 0) {
    const std::int64_t have =
        pi05 ? (have_prefix ? prefix.front().stamp_ns : 0) : (have_features ? features.front().stamp_ns : 0);
    if (have < t.features_stamp_ns) return false;
  }
  if (t.grounding_source_stamp_ns > 0 && grounding.source_stamp_ns < t.grounding_source_stamp_ns) return false;
  return t.depth_stamp_ns <= 0 || !depth || depth->newest_stamp_ns() >= t.depth_stamp_ns;
}

// Lockstep: waits (briefly) for the next sim_tick sample, takes its time, then waits for the inputs it
// names, 1 s at most: a lost best-effort sample makes the tick judge what there is (stale: a hold).
bool Node::Impl::lockstep_inputs(const std::atomic<bool>* stop, pipeline::TickInputs* in) {
  if (!sim_tick_rd.take(&sim_tick)) {
    std::this_thread::sleep_for(std::chrono::microseconds(200));
    return false;
  }
  // Simulated time never runs backwards: ages and the sub-goal's history depend on it.
  if (!core::plausible_stamp(sim_tick.stamp_ns) || sim_tick.stamp_ns < sim_now_ns.load(std::memory_order_acquire)) {
    log_line("pointactd: sim_tick %llu refused: stamp %lld is implausible or before the last one",
             static_cast<unsigned long long>(sim_tick.seq), static_cast<long long>(sim_tick.stamp_ns));
    return false;
  }
  sim_now_ns.store(sim_tick.stamp_ns, std::memory_order_release);
  const std::int64_t give_up_ns = core::monotonic_ns() + 1'000'000'000;
  bool grounding_seen = false;
  for (;;) {
    take_inputs(in);
    grounding_seen = grounding_seen || in->new_grounding != nullptr;
    if (lockstep_inputs_in() || stop->load(std::memory_order_acquire)) break;
    if (core::monotonic_ns() > give_up_ns) {
      log_line("pointactd: sim_tick %llu: not every input it names arrived within 1 s; ticking with what there is",
               static_cast<unsigned long long>(sim_tick.seq));
      break;
    }
    std::this_thread::sleep_for(std::chrono::microseconds(100));
  }
  if (grounding_seen) in->new_grounding = &grounding;  // taken by an earlier pass of the wait
  return true;
}

void Node::Impl::record(const pipeline::TickReport& r) {
  stats.ticks.fetch_add(1, std::memory_order_relaxed);
  stats.last_reasons.store(r.reasons, std::memory_order_relaxed);
  if (r.grounding_received) {
    (r.grounding_accepted ? stats.groundings_accepted : stats.groundings_rejected)
        .fetch_add(1, std::memory_order_relaxed);
  }
  if (r.subgoal_switched) stats.subgoal_switches.fetch_add(1, std::memory_order_relaxed);
  tick_lat.add(r.timing.total_ns);
  if (r.motion) {
    motion_tick_lat.add(r.timing.total_ns);
    head_lat.add(r.timing.head_ns);
    non_head_lat.add(r.timing.total_ns - r.timing.head_ns);
  }
}

void Node::Impl::publish_health(const pipeline::TickReport& r) {
  HealthCounters n;
  n.ticks = stats.ticks.load(std::memory_order_relaxed);
  n.chunks_published = stats.chunks_written.load(std::memory_order_relaxed);
  n.tick_p50_us = static_cast<std::uint32_t>(tick_lat.percentile(50) / 1000);
  n.tick_p99_us = static_cast<std::uint32_t>(tick_lat.percentile(99) / 1000);
  n.head_p50_us = static_cast<std::uint32_t>(head_lat.percentile(50) / 1000);
  n.head_p99_us = static_cast<std::uint32_t>(head_lat.percentile(99) / 1000);
  to_msg(r, n, clock.now(), &health_out.back());
  health_out.publish();
  signal_publisher();
}

void Node::Impl::control_loop(const std::atomic<bool>* stop) {
  call_hook("control");
  RatePacer pacer(cfg.rate_hz, cfg.control_mode == "fixed_rate");
  TransitionLog transitions;
  const auto health_period = static_cast<std::int64_t>(1e9 / cfg.health_rate_hz);
  std::int64_t next_health = core::monotonic_ns();
  pipeline::TickReport& rep = report;
  while (!stop->load(std::memory_order_acquire)) {
    pipeline::TickInputs in;
    if (lockstep) {
      if (!lockstep_inputs(stop, &in)) continue;
    } else {
      take_inputs(&in);
    }
    pipe->tick(in, &rep);
    record(rep);
    if (rep.publish) {
      if (cfg.log_ticks && rep.motion) {
        const double* dm = rep.chunk.displacement_m;
        log_line("pointactd: chunk %llu: head %.2f ms, tick %.2f ms, d = (%.3f, %.3f, %.3f) m",
                 static_cast<unsigned long long>(rep.chunk.seq), static_cast<double>(rep.timing.head_ns) / 1e6,
                 static_cast<double>(rep.timing.total_ns) / 1e6, dm[0], dm[1], dm[2]);
      }
      to_msg(rep.chunk, clock.now(), &chunk_out.back());
      chunk_out.publish();
      stats.chunks.fetch_add(1, std::memory_order_relaxed);
      if (rep.motion) stats.motion_chunks.fetch_add(1, std::memory_order_relaxed);
      signal_publisher();
    }
    transitions.observe(rep);
    const std::int64_t mono = core::monotonic_ns();
    if (mono >= next_health) {
      next_health = mono + health_period;
      publish_health(rep);
    }
    if (!lockstep) pacer.wait_next(rep.motion, stop);
  }
  // Shutting down: leave a hold as the arm's newest command.
  to_msg(pipe->shutdown_hold(), clock.now(), &chunk_out.back());
  chunk_out.publish();
  stats.chunks.fetch_add(1, std::memory_order_relaxed);
}

int Node::run(const std::atomic<bool>* stop) {
  Impl& m = *impl_;
  if (m.hook != nullptr) {
    m.pool->run_on_each(
        [](void* ctx, int, int thread) {
          auto* impl = static_cast<Impl*>(ctx);
          if (thread != 0) impl->call_hook("kernel");  // thread 0 is the caller (the control thread)
        },
        &m);
  }
  if (m.source) {
    if (const Status st = m.source->start({m.depth.get(), m.color.get()}); !st.is_ok()) {
      log_line("pointactd: sensor source: %s", st.message());
      return 1;
    }
  }
  m.helpers_stop = false;
  std::thread ingest([&m] { m.ingest_main(); });
  std::thread publisher([&m] { m.publisher_main(); });
  std::thread images([&m] { m.vlm_image_main(); });

  // Real-time settings after the helper threads exist (they must not inherit SCHED_FIFO or the pinning),
  // for the control thread and the kernel workers it waits on (same priority: no inversion).
  for (const std::string& w : core::apply_realtime(m.cfg.realtime)) log_line("pointactd: warning: %s", w.c_str());
  if (m.cfg.realtime.sched_fifo_priority > 0 || !m.cfg.realtime.cpus.empty()) {
    m.pool->run_on_each(
        [](void* ctx, int, int thread) {
          if (thread == 0) return;
          core::RealtimeSettings s = static_cast<Impl*>(ctx)->cfg.realtime;
          s.lock_memory = false;
          for (const std::string& w : core::apply_realtime(s)) {
            log_line("pointactd: warning: kernel worker %d: %s", thread, w.c_str());
          }
        },
        &m);
  }

  m.control_loop(stop);

  m.helpers_stop = true;
  m.ingest_ws.wake();
  m.signal_publisher();
  ingest.join();
  publisher.join();
  images.join();
  if (m.source) m.source->stop();
  return 0;
}

}  // namespace pointact::node
