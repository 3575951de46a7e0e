// pointact-rig: the simulated peers that let pointactd run end to end on one machine.
//   render   write a replay folder of the tabletop scene (pointactd's replay format)
//   bench    rendering throughput
//   demo     start pointactd and run pick-and-place episodes against it over loopback DDS
//   soak     the same system for minutes or hours with a fault every few seconds
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <string>
#include <vector>

#include "pointact/core/cli.h"
#include "pointact/geometry/calibration_file.h"
#include "pointact/rig/renderer.h"
#include "pointact/rig/scene.h"
#include "pointact/sensors/png_io.h"
#include "pointact/sensors/replay_folder.h"
#include "rig_tool.h"

namespace {

void usage(std::FILE* out) {
  std::fprintf(out,
               "Usage: pointact-rig COMMAND [OPTION]...\n"
               "Simulated camera, VLM, backbone and arm for pointactd (no robot, camera or GPU needed).\n"
               "\n"
               "  render --out DIR [--frames N] [--noise] [--seed S]\n"
               "      render the tabletop scene into a replay folder (frames.csv, depth/, color/,\n"
               "      calibration.yaml with the true intrinsics and T_base_cam)\n"
               "  bench [--frames N]\n"
               "      640x480 colour + depth + mask renders per second, with the renderer's name\n"
               "  demo --pointactd BIN --pointact-vlm BIN --model MODEL --out DIR [--short] [--servo] [--domain N]\n"
               "       [--vlm-format qwen3vl|molmo|gemini_er] [--check] [--security DIR]\n"
               "      start pointactd and pointact-vlm (against the stand-in VLM server) on loopback DDS and run\n"
               "      pick-and-place episodes driven by the model's chunks, each reported placed or not; prints a\n"
               "      report, writes DIR/report.json and DIR/contact_sheet.png; --servo: the grasp episodes servo\n"
               "      the arm to pointactd's target instead (models without a skill); --check exits 1 unless\n"
               "      chunks flowed, (--servo) the grasp episode switched sub-goal, malformed VLM replies gave no\n"
               "      motion and the arm held after pointactd's SIGKILL; --security DIR: DDS\n"
               "      Security with DIR from `pointact-security init --rig` (roles rig, pointactd, vlm-bridge)\n"
               "  soak --pointactd BIN --pointact-vlm BIN --model MODEL --out DIR [--minutes M | --seconds S]\n"
               "       [--fault-every S] [--episode-s S] [--warmup-s S] [--rss-growth-kib K] [--check] [--domain N]\n"
               "       [--vlm-format F] [--vl-width W] [--security DIR]\n"
               "      run pointactd and pointact-vlm against the rig at full rate (default 2 minutes) with a fault\n"
               "      every S s (default 5; round robin: malformed/failed/wrong-size VLM answers, camera and state\n"
               "      gaps, stale features, clock jumps of +-5 s, pointact-vlm and arm executor restarts); reports\n"
               "      chunks published/received/lost, pointactd's resident memory over time, tick p99 and every\n"
               "      hold with its reasons and cause (DIR/soak.json). --check exits 1 on a lost chunk, a hold\n"
               "      without a reason, memory growth after warm-up (default 30 s) beyond K KiB (default 2048),\n"
               "      a fault that did not land or was not recovered from (0.5 s of health naming none of the\n"
               "      reasons it causes, before the next fault), or pointactd dying; an interrupted or aborted\n"
               "      soak exits 1\n"
               "  vlm-server [--port P] [--format F] [--model NAME] [--seconds S] [--fault NAME]...\n"
               "      an OpenAI-compatible chat-completions server on 127.0.0.1 answering from the oracle on the\n"
               "      default tabletop scene; --fault queues one fault for the next request (latency, http500,\n"
               "      http429, malformed_body, truncated_body, reset, wrong_size, bad_reply)\n"
               "\n"
               "  collect --out DIR [--episodes N] [--condition in_distribution|position|task] [--seed S]\n"
               "          [--horizon H] [--max-s S] [--vl-width W] [--save-depth]\n"
               "      demonstrations of the scripted expert for the demo policy (models/train/), in simulated time:\n"
               "      the oracle's pixels lifted through the rendered depth as pointactd lifts them, pointactd's\n"
               "      sub-goal rule, the backbone's VL tokens of each frame, action-chunk labels; writes\n"
               "      DIR/data.safetensors and DIR/meta.json (default 150 episodes, horizon 8, seeds from 1;\n"
               "      models/train/reproduce.sh collects 300)\n"
               "\n"
               "  eval --pointactd BIN --pointact-vlm BIN --pointact-convert BIN --out DIR\n"
               "       --variant NAME=CHECKPOINT... | --model-variant NAME=MODEL... [--episodes N] [--seed S]\n"
               "       [--conditions in_distribution,position,task] [--execute-steps K] [--check-min-success F]\n"
               "       [--domain N] [--verbose] [--trace]\n"
               "      closed-loop evaluation through pointactd (lockstep: simulated time advanced per tick): each\n"
               "      checkpoint converted to int8, N episodes (default 50) per condition, the arm executing the\n"
               "      chunks (a new one every K ticks, default 4); success rates with 95%% Wilson intervals in\n"
               "      DIR/table.md, table.json, chart.png and\n"
               "      contact_sheet.png; --check-min-success F exits 1 if an in-distribution rate is below F\n"
               "\n"
               "  prefix-transfer [--layers L] [--tokens T] [--kv-width W] [--rate HZ] [--seconds S] [--domain N]\n"
               "      pi0.5's prefix K/V (one PrefixKv sample per layer) between two processes on loopback DDS:\n"
               "      observations assembled by pointactd's ingest code, latency, MB/s, CPU of each side\n"
               "\n"
               "  serve [--domain N] [--seconds S] [--hz F] [--security DIR]\n"
               "      publish the camera (realsense-ros topics) and a resting arm's robot state on loopback DDS\n"
               "      (for pointact-calib capture, or pointactd by hand)\n"
               "\n"
               "Exit status: 0 success, 1 failure, 2 usage error.\n");
}

int render_main(const std::vector<std::string>& args) {
  std::string out;
  int frames = 10;
  bool noise = false;
  std::uint64_t seed = 1;
  for (std::size_t i = 0; i < args.size(); ++i) {
    auto value = [&]() -> std::string {
      if (i + 1 >= args.size()) {
        std::fprintf(stderr, "pointact-rig render: %s needs a value\n", args[i].c_str());
        std::exit(2);
      }
      return args[++i];
    };
    if (args[i] == "--out") {
      out = value();
    } else if (args[i] == "--frames") {
      frames = static_cast<int>(pointact::core::int_arg("pointact-rig render", "--frames", value(), 1, 100000));
    } else if (args[i] == "--seed") {
      seed = std::strtoull(value().c_str(), nullptr, 10);
    } else if (args[i] == "--noise") {
      noise = true;
    } else {
      std::fprintf(stderr, "pointact-rig render: unknown option '%s'\n", args[i].c_str());
      return 2;
    }
  }
  if (out.empty() || frames < 1) {
    std::fprintf(stderr, "pointact-rig render: --out DIR is required and --frames must be >= 1\n");
    return 2;
  }
  using namespace pointact;
  rig::Scene scene = rig::make_tabletop_scene();
  std::string err;
  auto r = rig::Renderer::create(scene.color.width, scene.color.height, &err);
  if (!r) {
    std::fprintf(stderr, "pointact-rig: %s\n", err.c_str());
    return 1;
  }
  std::error_code ec;
  std::filesystem::create_directories(out + "/depth", ec);
  if (!ec) std::filesystem::create_directories(out + "/color", ec);
  if (ec) {
    std::fprintf(stderr, "pointact-rig: cannot create %s: %s\n", out.c_str(), ec.message().c_str());
    return 1;
  }
  err = geometry::save_calibration(out + "/calibration.yaml", rig::ground_truth_calibration(scene)).message();
  std::vector<sensors::ReplayFrame> index;
  rig::RgbdFrame f;
  for (int i = 0; i < frames && err.empty(); ++i) {
    if (!r->render(scene, &f, &err)) break;
    if (noise) rig::apply_depth_noise(rig::DepthNoise{}, seed + static_cast<std::uint64_t>(i), &f);
    char n[32];
    std::snprintf(n, sizeof n, "%06d.png", i);
    Status st = sensors::write_png_z16(out + "/depth/" + n, f.width, f.height, f.depth_mm.data());
    if (st.is_ok()) st = sensors::write_png_rgb8(out + "/color/" + n, f.width, f.height, f.rgb.data());
    err = st.message();
    index.push_back(
        {1'700'000'000'000'000'000LL + i * 33'333'333LL, std::string("depth/") + n, std::string("color/") + n});
    std::fprintf(stderr, "\rrendered %d/%d", i + 1, frames);
  }
  std::fprintf(stderr, "\n");
  if (err.empty()) err = sensors::write_replay_index(out, index).message();
  if (!err.empty()) {
    std::fprintf(stderr, "pointact-rig: %s\n", err.c_str());
    return 1;
  }
  std::printf("wrote %s: %d frames 640x480 (%s), calibration.yaml\n", out.c_str(), frames, r->description().c_str());
  return 0;
}

int bench_main(const std::vector<std::string>& args) {
  int frames = 120;
  if (args.size() == 2 && args[0] == "--frames") {
    frames = static_cast<int>(pointact::core::int_arg("pointact-rig bench", "--frames", args[1], 1, 100000));
  } else if (!args.empty()) {
    std::fprintf(stderr, "pointact-rig bench: usage: bench [--frames N]\n");
    return 2;
  }
  using namespace pointact;
  rig::Scene scene = rig::make_tabletop_scene();
  std::string err;
  auto r = rig::Renderer::create(scene.color.width, scene.color.height, &err);
  if (!r) {
    std::fprintf(stderr, "pointact-rig: %s\n", err.c_str());
    return 1;
  }
  rig::RgbdFrame f;
  r->render(scene, &f, &err);  // warm-up (shader JIT)
  const auto t0 = std::chrono::steady_clock::now();
  for (int i = 0; i < frames; ++i) {
    scene.bodies[1].T_base_body.translation().x() += 1e-4;  // a changing scene, as in the demo
    if (!r->render(scene, &f, &err)) {
      std::fprintf(stderr, "pointact-rig: %s\n", err.c_str());
      return 1;
    }
  }
  const double s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  std::printf("render 640x480 colour + depth + mask: %.1f frames/s (%d frames, %.2f ms each) on %s\n", frames / s,
              frames, 1e3 * s / frames, r->description().c_str());
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  if (argc < 2) {
    usage(stderr);
    return 2;
  }
  const std::string cmd = argv[1];
  const std::vector<std::string> args(argv + 2, argv + argc);
  if (cmd == "--help" || cmd == "-h" || cmd == "help") {
    usage(stdout);
    return 0;
  }
  if (cmd == "render") return render_main(args);
  if (cmd == "bench") return bench_main(args);
  if (cmd == "demo") return pointact::rig::demo_main(args);
  if (cmd == "soak") return pointact::rig::soak_main(args);
  if (cmd == "serve") return pointact::rig::serve_main(args);
  if (cmd == "vlm-server") return pointact::rig::vlm_server_main(args);
  if (cmd == "prefix-transfer") return pointact::rig::prefix_transfer_main(args);
  if (cmd == "collect") return pointact::rig::collect_main(args);
  if (cmd == "eval") return pointact::rig::eval_main(args);
  std::fprintf(stderr, "pointact-rig: unknown command '%s' (see --help)\n", cmd.c_str());
  return 2;
}
