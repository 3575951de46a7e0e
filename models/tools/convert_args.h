// pointact-convert's parsed command line, shared by its GR00T commands (pointact_convert.cpp) and its
// π0.5 commands (pi05_commands.cpp): the architecture is the checkpoint's, the options are one set.
#pragma once

#include <string>

namespace pointact::tools {

struct ConvertArgs {
  std::string cmd, checkpoint, inputs, out, embodiment_arg, spatial_mlp, norm_stats, injection = "adarms_cond";
  int embodiment = -1, vl_tokens = 122, prefix_tokens = 816, threads = 2, repeat = 1;
  bool int8 = false, no_spatial = false, unnormalise = false;
};

/// convert / inspect / run for a π0.5 expert; the exit status (0 ok, 1 failure, 2 usage).
int pi05_main(const ConvertArgs& a);

}  // namespace pointact::tools
