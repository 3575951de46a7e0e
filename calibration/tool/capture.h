// pointact-calib capture: synchronised calibration samples from a live setup over DDS (the topics
// pointactd uses): colour + aligned depth from a realsense-ros style camera and the robot's TCP pose.
#pragma once

namespace pointact::calibration {
int cmd_capture(int argc, char** argv);
}
