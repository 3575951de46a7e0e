#include "health_gate.h"

#include <chrono>
#include <cstdio>
#include <cstring>
#include <thread>

#include "pointact/core/clock.h"
#include "pointact/dds/endpoint.h"
#include "pointact/dds/participant.h"
#include "pointact/msgs/msgs.h"
#include "pointact/pipeline/tick_types.h"

namespace pointact::firmware {

namespace {

const char* state_name(std::uint8_t state) {
  switch (state) {
    case 0:
      return "ok";
    case 1:
      return "degraded";
    case 2:
      return "holding";
    case 3:
      return "fault";
    default:
      return "unknown";
  }
}

}  // namespace

Status parse_reason_list(const std::string& text, std::uint32_t* mask) {
  *mask = 0;
  if (text.empty() || text == "none") return Status::ok();
  std::size_t start = 0;
  while (start <= text.size()) {
    const std::size_t comma = text.find(',', start);
    const std::string name = text.substr(start, comma == std::string::npos ? std::string::npos : comma - start);
    int found = -1;
    for (int i = 0; i < pipeline::kNumReasons; ++i) {
      if (name == pipeline::reason_name(i)) found = i;
    }
    if (found < 0) {
      std::string known;
      for (int i = 0; i < pipeline::kNumReasons; ++i) known += std::string(i ? ", " : "") + pipeline::reason_name(i);
      return Status::error(StatusCode::kInvalidArgument, "unknown health reason '%s' (known: %s)", name.c_str(),
                           known.c_str());
    }
    *mask |= 1u << found;
    if (comma == std::string::npos) break;
    start = comma + 1;
  }
  return Status::ok();
}

bool health_acceptable(std::uint8_t state, std::uint32_t reasons, std::uint32_t allowed_reasons) {
  if (state == static_cast<std::uint8_t>(msgs::HealthState::kOk)) return true;
  if (state == static_cast<std::uint8_t>(msgs::HealthState::kFault)) return false;
  return (reasons & ~allowed_reasons) == 0;
}

int wait_healthy(const node::NodeConfig& cfg, const HealthGate& gate) {
  dds::Participant pp;
  if (const Status st = pp.create(cfg.dds); !st.is_ok()) {
    std::fprintf(stderr, "pointactd: health gate: %s\n", st.message());
    return 1;
  }
  dds::Reader<msgs::Health> reader;
  if (const Status st = reader.create(pp.handle()); !st.is_ok()) {
    std::fprintf(stderr, "pointactd: health gate: %s\n", st.message());
    return 1;
  }
  char allowed[512];
  pipeline::reasons_to_text(gate.allowed_reasons, allowed, sizeof allowed);
  std::printf("health gate: waiting up to %.0f s for pointactd's Health on DDS domain %d to be ok%s%s for %.1f s\n",
              gate.timeout_s, cfg.dds.domain_id, gate.allowed_reasons ? " or hold only for " : "", allowed,
              gate.healthy_for_s);
  std::fflush(stdout);

  const std::int64_t start_ns = core::now_ns();
  const std::int64_t mono_start = core::monotonic_ns();
  const auto timeout_ns = static_cast<std::int64_t>(gate.timeout_s * 1e9);
  const auto hold_ns = static_cast<std::int64_t>(gate.healthy_for_s * 1e9);
  msgs::Health h{};
  std::int64_t streak_since = -1;  // monotonic time of the first acceptable sample of the current streak
  std::uint64_t streak_ticks = 0;
  std::int64_t last_sample_mono = 0;
  std::uint64_t samples = 0;
  char last[640] = "none";
  while (core::monotonic_ns() - mono_start < timeout_ns) {
    bool got = false;
    while (reader.take(&h)) {
      if (h.stamp_ns < start_ns - 1'000'000'000) continue;  // an old sample, from before this gate began
      got = true;
      ++samples;
      char reasons[512];
      pipeline::reasons_to_text(h.reasons, reasons, sizeof reasons);
      std::snprintf(last, sizeof last, "state %s, reasons %s, ticks %llu", state_name(h.state),
                    h.reasons ? reasons : "none", static_cast<unsigned long long>(h.ticks));
      const std::int64_t mono = core::monotonic_ns();
      if (!health_acceptable(h.state, h.reasons, gate.allowed_reasons)) {
        streak_since = -1;
        continue;
      }
      // A streak needs ticks advancing and Health arriving: a gap of more than 1 s (5 samples at the
      // default rate) starts it again.
      if (streak_since >= 0 && (h.ticks <= streak_ticks || mono - last_sample_mono > 1'000'000'000)) streak_since = -1;
      last_sample_mono = mono;
      if (streak_since < 0) streak_since = mono;
      streak_ticks = h.ticks;
      if (mono - streak_since >= hold_ns && h.ticks > 0) {
        std::printf("health gate: passed after %.1f s (%s)\n", (mono - mono_start) * 1e-9, last);
        return 0;
      }
    }
    if (!got) std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
  if (samples == 0) {
    std::fprintf(stderr, "pointactd: health gate FAILED: no Health from pointactd on DDS domain %d within %.0f s\n",
                 cfg.dds.domain_id, gate.timeout_s);
  } else {
    std::fprintf(stderr,
                 "pointactd: health gate FAILED: Health not acceptable for %.1f s within %.0f s (%llu samples; last: "
                 "%s; allowed reasons: %s)\n",
                 gate.healthy_for_s, gate.timeout_s, static_cast<unsigned long long>(samples), last,
                 gate.allowed_reasons ? allowed : "none");
  }
  return 1;
}

}  // namespace pointact::firmware
