// Subcommands of pointact-rig (tool/main.cpp dispatches).
#pragma once

#include <string>
#include <vector>

namespace pointact::rig {

int demo_main(const std::vector<std::string>& args);
int serve_main(const std::vector<std::string>& args);
int soak_main(const std::vector<std::string>& args);
int vlm_server_main(const std::vector<std::string>& args);
int prefix_transfer_main(const std::vector<std::string>& args);
int collect_main(const std::vector<std::string>& args);
int eval_main(const std::vector<std::string>& args);

}  // namespace pointact::rig
