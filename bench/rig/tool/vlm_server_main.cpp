// pointact-rig vlm-server: the stand-in VLM server as a process, for trying pointact-vlm by hand. It
// answers every request from the oracle on one render of the default tabletop scene.
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <thread>

#include "pointact/core/cli.h"
#include "pointact/rig/oracle.h"
#include "pointact/rig/renderer.h"
#include "pointact/rig/scene.h"
#include "pointact/rig/vlm_server.h"
#include "rig_tool.h"

namespace pointact::rig {

int vlm_server_main(const std::vector<std::string>& args) {
  VlmServerConfig cfg;
  std::string format_name = "qwen3vl", target = "red cube", placement = "plate";
  double seconds = 0;
  std::vector<VlmFault> faults;
  for (std::size_t i = 0; i < args.size(); ++i) {
    auto value = [&]() -> std::string {
      if (i + 1 >= args.size()) {
        std::fprintf(stderr, "pointact-rig vlm-server: %s needs a value\n", args[i].c_str());
        std::exit(2);
      }
      return args[++i];
    };
    if (args[i] == "--port") {
      cfg.port = static_cast<int>(core::int_arg("pointact-rig vlm-server", "--port", value(), 0, 65535));
    } else if (args[i] == "--format") {
      format_name = value();
    } else if (args[i] == "--model") {
      cfg.model = value();
    } else if (args[i] == "--target") {
      target = value();
    } else if (args[i] == "--placement") {
      placement = value();
    } else if (args[i] == "--seconds") {
      seconds = core::number_arg("pointact-rig vlm-server", "--seconds", value(), 0.1, 1e7);
    } else if (args[i] == "--fault") {
      VlmFault f;
      const std::string name = value();
      if (!vlm_fault_from_name(name, &f)) {
        std::fprintf(stderr, "pointact-rig vlm-server: --fault: unknown fault '%s'\n", name.c_str());
        return 2;
      }
      faults.push_back(f);
    } else {
      std::fprintf(stderr, "pointact-rig vlm-server: unknown option '%s'\n", args[i].c_str());
      return 2;
    }
  }
  vlm::ReplyFormat format;
  if (!vlm::reply_format_from_name(format_name, &format)) {
    std::fprintf(stderr, "pointact-rig vlm-server: --format: unknown format '%s' (qwen3vl, molmo, gemini_er)\n",
                 format_name.c_str());
    return 2;
  }
  const Scene scene = make_tabletop_scene();
  const int ti = scene.find(target), pi = scene.find(placement);
  if (ti < 0 || pi < 0) {
    std::fprintf(stderr, "pointact-rig vlm-server: the scene has no '%s' or no '%s'\n", target.c_str(),
                 placement.c_str());
    return 2;
  }
  std::string err;
  std::unique_ptr<Renderer> renderer = Renderer::create(scene.color.width, scene.color.height, &err);
  RgbdFrame frame;
  if (!renderer || !renderer->render(scene, &frame, &err)) {
    std::fprintf(stderr, "pointact-rig vlm-server: %s\n", err.c_str());
    return 1;
  }
  PixelPoint tp, pp;
  if (!oracle_target_pixel(frame, scene.bodies[static_cast<std::size_t>(ti)].instance_id, &tp) ||
      !oracle_region_pixel(scene, scene.bodies[static_cast<std::size_t>(pi)], &pp)) {
    std::fprintf(stderr, "pointact-rig vlm-server: the target or placement is not visible\n");
    return 1;
  }
  cfg.expect_width = frame.width;
  cfg.expect_height = frame.height;
  std::unique_ptr<VlmServer> server;
  const Status st = VlmServer::start(
      cfg,
      [&](const VlmRequestSeen& req, double scale, std::string* content, std::string*) {
        *content = vlm_reply_text(format, tp, target, pp, placement, req.width, req.height, scale);
        return true;
      },
      &server);
  if (!st.is_ok()) {
    std::fprintf(stderr, "pointact-rig vlm-server: %s\n", st.message());
    return 1;
  }
  for (VlmFault f : faults) server->push_fault(f);
  std::printf("pointact-rig vlm-server: %s (model '%s', %s replies, %dx%d images)\n", server->url().c_str(),
              cfg.model.c_str(), format_name.c_str(), cfg.expect_width, cfg.expect_height);
  std::fflush(stdout);
  const auto end = std::chrono::steady_clock::now() + std::chrono::duration<double>(seconds > 0 ? seconds : 1e9);
  while (std::chrono::steady_clock::now() < end) std::this_thread::sleep_for(std::chrono::milliseconds(100));
  std::printf("pointact-rig vlm-server: %d chat requests\n", server->chat_requests());
  return 0;
}

}  // namespace pointact::rig
