// The pointact-calib commands, one file each (cmd_<name>.cpp); main.cpp dispatches on argv[1].
#pragma once

namespace pointact::calibration {

int cmd_intrinsics(int argc, char** argv);
int cmd_handeye(int argc, char** argv);
int cmd_depthcheck(int argc, char** argv);
int cmd_lift(int argc, char** argv);
int cmd_camera_info(int argc, char** argv);
int cmd_synth(int argc, char** argv);
/// Synchronised calibration samples from a live setup over DDS (capture.cpp).
int cmd_capture(int argc, char** argv);

}  // namespace pointact::calibration
