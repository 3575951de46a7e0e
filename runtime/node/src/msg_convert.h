// pointactd's DDS boundary: DDS samples into the pipeline's plain structs and the pipeline's outputs
// into DDS samples. The only place where both worlds meet, so the enums' equality is checked here.
#pragma once

#include "pointact/msgs/msgs.h"
#include "pointact/pipeline/pipeline.h"

namespace pointact::node {

void from_msg(const msgs::RobotState& m, pipeline::RobotState* out);
void from_msg(const msgs::Instruction& m, pipeline::Instruction* out);
void from_msg(const msgs::Grounding& m, pipeline::Grounding* out);
pipeline::VlFeaturesView view_of(const msgs::VlFeatures& m);
pipeline::PrefixKvLayerView view_of(const msgs::PrefixKv& m);
void to_msg(const pipeline::ActionChunk& c, std::int64_t publish_stamp_ns, msgs::ActionChunk* out);
/// Health from the tick's report; tick/head latency percentiles and counters are the node's.
struct HealthCounters {
  std::uint64_t ticks = 0, chunks_published = 0;
  std::uint32_t tick_p50_us = 0, tick_p99_us = 0, head_p50_us = 0, head_p99_us = 0;
};
void to_msg(const pipeline::TickReport& r, const HealthCounters& counters, std::int64_t stamp_ns, msgs::Health* out);

}  // namespace pointact::node
