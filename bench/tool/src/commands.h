// pointact-bench's subcommands and the options they share.
#pragma once

#include <string>
#include <vector>

namespace pointact::bench {

struct Options {
  std::vector<std::string> checkpoints;  ///< GR00T checkpoint folders or device models, one per horizon
  int embodiment = -1;                   ///< required for checkpoint folders
  std::vector<std::string> precisions = {"int8", "fp32"};
  std::vector<int> threads = {1, 2};
  std::vector<std::string> kv = {"cold", "warm"};
  int vl_tokens = 122;
  int prefix_tokens = 816;  ///< π0.5 models: prefix rows per layer (3 images of 256 + the prompt)
  int chunks = 30, warmup = 2;
  int ticks = 200;          ///< pipeline: timed ticks
  int profile_chunks = 0;   ///< head: profiled chunks per configuration (0: no profile)
  int spatial_reps = 2000;  ///< pipeline: spatial-path repetitions
  std::string json_path, markdown_path;
  std::string save_dir;  ///< head: inputs and pointact's chunks for the peer
};

int run_head(const Options& o);
int run_pipeline(const Options& o);
int run_memory(const Options& o, const char* argv0);

}  // namespace pointact::bench
