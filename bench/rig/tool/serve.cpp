// pointact-rig serve (see below).
#include <dds/dds.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <deque>
#include <filesystem>
#include <fstream>
#include <memory>
#include <random>
#include <sstream>
#include <thread>

#include "camera_publisher.h"
#include "pointact/core/cli.h"
#include "pointact/core/clock.h"
#include "pointact/core/file_io.h"
#include "pointact/dds/participant.h"
#include "pointact/dds/pointactd_peer.h"
#include "pointact/geometry/calibration_file.h"
#include "pointact/msgs/msgs.h"
#include "pointact/rig/arm_sim.h"
#include "pointact/rig/backbone_sim.h"
#include "pointact/rig/scene.h"
#include "rig_tool.h"

namespace pointact::rig {

// pointact-rig serve: the rig's camera and a resting arm on DDS, nothing else (no pointactd, no VLM):
// for pointact-calib capture, and for trying pointactd by hand against a camera and a robot state.
int serve_main(const std::vector<std::string>& args) {
  int domain = 0;
  double seconds = 10, hz = 15;
  std::string security;
  for (std::size_t i = 0; i < args.size(); i += 2) {  // --option value pairs
    if (i + 1 >= args.size()) {
      std::fprintf(stderr, "pointact-rig serve: %s needs a value\n", args[i].c_str());
      return 2;
    }
    const std::string& v = args[i + 1];
    if (args[i] == "--domain") {
      domain = static_cast<int>(core::int_arg("pointact-rig serve", "--domain", v, 0, 232));
    } else if (args[i] == "--seconds") {
      seconds = core::number_arg("pointact-rig serve", "--seconds", v, 0.0, 1e7);
    } else if (args[i] == "--security") {
      security = v;
    } else if (args[i] == "--hz") {
      hz = core::number_arg("pointact-rig serve", "--hz", v, 0.0, 60.0);
    } else {
      std::fprintf(stderr, "pointact-rig serve: unknown option '%s' (see --help)\n", args[i].c_str());
      return 2;
    }
  }
  if (!(seconds > 0) || !(hz > 0 && hz <= 60)) {
    std::fprintf(stderr, "pointact-rig serve: --seconds > 0, --hz in (0, 60]\n");
    return 2;
  }
  std::string err;
  Scene scene = make_tabletop_scene();
  auto renderer = Renderer::create(scene.color.width, scene.color.height, &err);
  if (!renderer) {
    std::fprintf(stderr, "pointact-rig serve: %s\n", err.c_str());
    return 1;
  }
  dds::Participant pp;
  dds::DdsSettings ds;
  ds.domain_id = domain;
  ds.profile = "loopback";
  if (!security.empty()) ds.security = {security, "rig"};
  CameraPublisher cam;
  dds::Writer<msgs::RobotState> state_wr;
  Status st = pp.create(ds);
  if (st.is_ok()) st = state_wr.create(pp.handle());
  if (st.is_ok()) st = cam.pub.create(pp.handle());
  if (!st.is_ok()) {
    std::fprintf(stderr, "pointact-rig serve: %s\n", st.message());
    return 1;
  }
  ArmSim arm(ArmConfig{}, Eigen::Vector3d(0.45, 0.0, 0.30));
  RgbdFrame frame;
  if (!renderer->render(scene, &frame, &err)) {
    std::fprintf(stderr, "pointact-rig serve: %s\n", err.c_str());
    return 1;
  }
  std::printf("pointact-rig serve: camera (%s) and a resting arm on loopback DDS domain %d at %.0f Hz for %.0f s\n",
              renderer->description().c_str(), domain, hz, seconds);
  std::fflush(stdout);
  const auto t0 = std::chrono::steady_clock::now();
  long frames = 0;
  while (std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count() < seconds) {
    const std::int64_t now = core::now_ns();
    msgs::RobotState state{};
    arm.fill_state(&state);
    state.stamp_ns = now;
    (void)state_wr.write(state);
    cam.publish(frame, scene.color, now);
    ++frames;
    std::this_thread::sleep_until(t0 + std::chrono::duration<double>(frames / hz));
  }
  std::printf("pointact-rig serve: %ld frames published\n", frames);
  return 0;
}

}  // namespace pointact::rig
