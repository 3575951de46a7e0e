# calibration/: pointact-calib (intrinsics, hand-eye, depth checks). Filled by the calibration issue;
# nothing is built here yet. The calibration *file* format lives in runtime/geometry.
