#include "rig_session.h"

#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <thread>

#include "pointact/core/cli.h"
#include "pointact/core/clock.h"
#include "pointact/core/file_io.h"
#include "pointact/models/device_model.h"
#include "pointact/rig/oracle.h"

namespace pointact::rig {

bool SharedArm::measure(void* ctx, arm::MeasuredPose* out) {
  auto* s = static_cast<SharedArm*>(ctx);
  std::lock_guard<std::mutex> lock(s->mu);
  msgs::RobotState st{};
  s->arm->fill_state(&st);
  for (int i = 0; i < 3; ++i) out->p_base_m[i] = st.tcp_position_m[i], out->rotvec_rad[i] = st.tcp_rotvec_rad[i];
  out->gripper_width_m = st.finger_width_m[0] + st.finger_width_m[1];
  return true;
}

void SharedArm::sink(void* ctx, const arm::Setpoint& sp) {
  auto* s = static_cast<SharedArm*>(ctx);
  if (sp.state == arm::ExecState::kTracking) s->tracking_setpoints.fetch_add(1, std::memory_order_relaxed);
  std::lock_guard<std::mutex> lock(s->mu);
  s->arm->command(sp);
}

void SharedArm::log(void* ctx, const char* line) {
  auto* s = static_cast<SharedArm*>(ctx);
  s->events.fetch_add(1, std::memory_order_relaxed);
  if (s->print_events) std::printf("   [arm] %s\n", line);
}

arm::ArmLoopIo SharedArm::io() {
  arm::ArmLoopIo io;
  io.measure = measure;
  io.sink = sink;
  io.log = log;
  io.ctx = this;
  return io;
}

const std::string* option_value(const char* tool, const std::vector<std::string>& args, std::size_t* i) {
  if (*i + 1 >= args.size()) {
    std::fprintf(stderr, "%s: %s needs a value\n", tool, args[*i].c_str());
    return nullptr;
  }
  return &args[++*i];
}

bool parse_session_option(const char* tool, const std::vector<std::string>& args, std::size_t* ip, SessionOptions* o) {
  const std::string& a = args[*ip];
  const bool takes_value = a == "--pointactd" || a == "--pointact-vlm" || a == "--vlm-format" || a == "--model" ||
                           a == "--out" || a == "--domain" || a == "--vl-width" || a == "--security";
  if (!takes_value) {
    std::fprintf(stderr, "%s: unknown option '%s' (see pointact-rig --help)\n", tool, a.c_str());
    return false;
  }
  const std::string* value = option_value(tool, args, ip);
  if (value == nullptr) return false;
  const std::string& v = *value;
  if (a == "--pointactd") {
    o->pointactd = v;
  } else if (a == "--pointact-vlm") {
    o->pointact_vlm = v;
  } else if (a == "--vlm-format") {
    o->vlm_format = v;
  } else if (a == "--model") {
    o->model = v;
  } else if (a == "--out") {
    o->out = v;
  } else if (a == "--security") {
    o->security = v;
  } else if (a == "--domain") {
    o->domain = static_cast<int>(core::int_arg(tool, "--domain", v, 0, 232));
  } else {
    o->vl_width = static_cast<int>(core::int_arg(tool, "--vl-width", v, 1, 65536));
  }
  return true;
}

bool finish_session_options(const char* tool, SessionOptions* o) {
  if (o->pointactd.empty() || o->pointact_vlm.empty() || o->model.empty() || o->out.empty()) {
    std::fprintf(stderr, "%s: --pointactd, --pointact-vlm, --model and --out are required (see pointact-rig --help)\n",
                 tool);
    return false;
  }
  std::error_code ec;
  const std::string cwd = std::filesystem::current_path(ec).string();
  if (o->model[0] != '/') o->model = cwd + "/" + o->model;
  if (!o->security.empty() && o->security[0] != '/') o->security = cwd + "/" + o->security;
  return true;
}

std::string read_log(const std::string& path) {
  std::string text;
  const Status st = core::read_file(path, &text);
  return st.is_ok() ? text : st.message();
}

// The rig's VLM: the frame the request's image is (nearest in pixels; the JPEG is lossy), the oracle's
// points on its mask with the episode's realism (noise, latency), in the bridge's point format.
bool RigSession::answer(const VlmRequestSeen& req, double scale, std::string* content, std::string* error) {
  double latency_s = 0;
  {
    std::lock_guard<std::mutex> lock(oracle.mu);
    if (!oracle.active || oracle.frames.empty()) {
      *error = "no episode running";
      return false;
    }
    const StoredFrame* best = nullptr;
    double best_diff = 1e300;
    for (const StoredFrame& f : oracle.frames) {
      if (f.rgb.size() != req.rgb.size()) continue;
      double diff = 0;
      for (std::size_t i = 0; i < f.rgb.size(); i += 97) diff += std::abs(int{f.rgb[i]} - int{req.rgb[i]});
      if (diff < best_diff) best_diff = diff, best = &f;
    }
    if (best == nullptr) {
      *error = "the image is none of this episode's frames";
      return false;
    }
    const EpisodeSpec& spec = oracle.spec;
    RgbdFrame fm;
    fm.width = req.width;
    fm.height = req.height;
    fm.mask = best->mask;
    PixelPoint tp, place_px;
    if (!oracle_target_pixel(fm, best->scene.bodies[static_cast<std::size_t>(oracle.target_idx)].instance_id, &tp) ||
        !oracle_region_pixel(best->scene, best->scene.bodies[static_cast<std::size_t>(oracle.place_idx)], &place_px)) {
      *error = "the target or the placement is not visible";
      return false;
    }
    (void)realistic_vlm(spec.vlm, &oracle.rng, &tp, &place_px);  // noise only: faults are the server's
    *content = vlm_reply_text(vlm_format_, tp, spec.target, place_px, spec.placement, fm.width, fm.height, scale);
    std::uniform_real_distribution<double> jitter(0.9, 1.1);
    latency_s = spec.vlm.latency_s * jitter(oracle.rng);
  }
  std::this_thread::sleep_for(std::chrono::duration<double>(latency_s));  // the VLM thinking
  return true;
}

void RigSession::begin_episode(const EpisodeSpec& spec, int target_idx, int place_idx) {
  std::lock_guard<std::mutex> lock(oracle.mu);
  oracle.frames.clear();
  oracle.spec = spec;
  oracle.active = true;
  oracle.target_idx = target_idx;
  oracle.place_idx = place_idx;
}

void RigSession::end_episode() {
  std::lock_guard<std::mutex> lock(oracle.mu);
  oracle.active = false;
}

void RigSession::remember_frame(StoredFrame frame) {
  std::lock_guard<std::mutex> lock(oracle.mu);
  oracle.frames.push_back(std::move(frame));
  if (oracle.frames.size() > 40) oracle.frames.pop_front();
}

bool RigSession::start(const SessionOptions& o, const char* tool) {
  opt_ = o;
  std::string err;
  std::error_code ec;
  std::filesystem::create_directories(opt_.out, ec);
  if (ec) {
    std::fprintf(stderr, "%s: cannot create %s: %s\n", tool, opt_.out.c_str(), ec.message().c_str());
    return false;
  }
  if (!vlm::reply_format_from_name(opt_.vlm_format, &vlm_format_)) {
    std::fprintf(stderr, "%s: --vlm-format: unknown format '%s' (qwen3vl, molmo, gemini_er)\n", tool,
                 opt_.vlm_format.c_str());
    return false;
  }
  const Scene s0 = make_tabletop_scene();
  renderer = Renderer::create(s0.color.width, s0.color.height, &err);
  if (!renderer) {
    std::fprintf(stderr, "%s: %s\n", tool, err.c_str());
    return false;
  }
  dds::DdsSettings dds_settings;
  dds_settings.domain_id = opt_.domain;
  dds_settings.profile = "loopback";
  if (!opt_.security.empty()) dds_settings.security = {opt_.security, "rig"};
  // The model says what the backbone must send (pointactd reports a model it cannot open).
  models::DeviceModel dm;
  if (models::open_device_model(opt_.model, &dm).is_ok() && dm.info.architecture == models::kArchitecturePi05) {
    pi05 = true;
    prefix_cfg.layers = dm.info.pi05.depth;
    prefix_cfg.kv_width = dm.info.pi05.kv_heads * dm.info.pi05.head_dim;
    std::printf("model: pi0.5 expert (%d layers): the backbone stand-in sends prefix K/V, %d tokens per layer\n",
                prefix_cfg.layers, prefix_cfg.tokens);
  }
  Status st = pp.create(dds_settings);
  if (st.is_ok()) st = peer.create(pp.handle(), pi05);
  if (st.is_ok()) st = cam.pub.create(pp.handle());
  if (!st.is_ok()) {
    std::fprintf(stderr, "%s: %s\n", tool, st.message());
    return false;
  }
  vlm_cfg_.expect_width = s0.color.width;
  vlm_cfg_.expect_height = s0.color.height;
  st = VlmServer::start(
      vlm_cfg_,
      [this](const VlmRequestSeen& q, double k, std::string* c, std::string* e) { return answer(q, k, c, e); },
      &vlm_server);
  if (st.is_ok()) st = grounding_rd.create(pp.handle());
  if (!st.is_ok()) {
    std::fprintf(stderr, "%s: %s\n", tool, st.message());
    return false;
  }
  if (!bridge.start(opt_.pointact_vlm, opt_.out, vlm_server->url(), vlm_cfg_.model, opt_.vlm_format, opt_.domain,
                    opt_.security, &err)) {
    std::fprintf(stderr, "%s: %s\n", tool, err.c_str());
    return false;
  }
  std::printf("VLM: the stand-in server on %s (%s replies), reached through pointact-vlm\n", vlm_server->url().c_str(),
              opt_.vlm_format.c_str());
  if (!pointactd.start(opt_.pointactd, opt_.model, opt_.out, opt_.domain, opt_.security,
                       {opt_.lockstep, opt_.allow_no_spatial_mlp}, &err)) {
    std::fprintf(stderr, "%s: %s\n", tool, err.c_str());
    return false;
  }
  pointactd_started_mono_ns = core::monotonic_ns();
  // pointactd is up when its chunk writer and health writer match our readers.
  bool up = false;
  for (int i = 0; i < 300 && !up; ++i) {
    up = peer.chunk.matched_writers() > 0 && peer.health.matched_writers() > 0 && grounding_rd.matched_writers() > 0;
    int status = 0;
    if (pointactd.exited(&status)) {
      std::fprintf(stderr, "%s: pointactd exited at start-up:\n%s", tool,
                   read_log(opt_.out + "/pointactd.log").c_str());
      return false;
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(50));
  }
  if (!up) {
    std::fprintf(stderr, "%s: pointactd or pointact-vlm did not come up within 15 s:\n%s\n%s", tool,
                 read_log(opt_.out + "/pointactd.log").c_str(), read_log(opt_.out + "/pointact-vlm.log").c_str());
    pointactd.stop();
    return false;
  }
  return true;
}

void RigSession::stop() {
  pointactd.stop();
  bridge.stop();
}

std::string RigSession::machine_description() {
  char host[128] = "unknown";
  gethostname(host, sizeof host);
  std::string machine = std::string(host) + ", " + std::to_string(std::thread::hardware_concurrency()) + " CPUs";
  std::ifstream cpuinfo("/proc/cpuinfo");
  for (std::string line; std::getline(cpuinfo, line);) {
    if (line.rfind("model name", 0) == 0) {
      machine = line.substr(line.find(':') + 2) + ", " + std::to_string(std::thread::hardware_concurrency()) + " CPUs";
      break;
    }
  }
  return machine;
}

void RigSession::publish_backbone(const BackboneConfig& vl, const RgbdFrame& frame, const std::string& instruction,
                                  std::uint64_t episode_id, std::int64_t stamp_ns) {
  if (!pi05) {
    // Before the first rendered frame the backbone has seen nothing: no sample, as a real one would not.
    if (make_vl_features(vl, frame.rgb.empty() ? nullptr : frame.rgb.data(), frame.width, frame.height, instruction,
                         episode_id, stamp_ns, features.get())) {
      (void)peer.features.write(*features);
    }
    return;
  }
  ++prefix_observation;
  for (int l = 0; l < prefix_cfg.layers; ++l) {
    make_prefix_kv_layer(prefix_cfg, instruction, episode_id, prefix_observation, l, stamp_ns, prefix.get());
    (void)peer.prefix.write(*prefix);
  }
}

}  // namespace pointact::rig
