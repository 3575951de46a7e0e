// A recorded RGB-D session on disk, as pointactd replays it and the rig writes it:
//
//   <folder>/frames.csv        header "stamp_ns,depth,color", then one line per frame: the source stamp
//                              (int64 ns, strictly increasing), the depth and the color file, relative
//   <folder>/depth/NNNNNN.png  16-bit gray PNG, z16 in units of the calibration's depth_scale_m,
//                              aligned to color (same size as the color image, 0 = no data)
//   <folder>/color/NNNNNN.png  8-bit RGB PNG
//   <folder>/calibration.yaml  the calibration file of the camera (README "Calibration file")
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "pointact/core/status.h"

namespace pointact::sensors {

struct ReplayFrame {
  std::int64_t stamp_ns = 0;
  std::string depth_path, color_path;  ///< absolute (folder joined)
};

/// Reads and checks frames.csv (every file present, stamps increasing).
Status read_replay_index(const std::string& folder, std::vector<ReplayFrame>* frames);
/// Writes frames.csv for `frames` (paths relative to the folder).
Status write_replay_index(const std::string& folder, const std::vector<ReplayFrame>& frames);

}  // namespace pointact::sensors
