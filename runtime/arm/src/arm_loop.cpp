#include "pointact/arm/arm_loop.h"

#include <algorithm>
#include <cstdarg>
#include <cstdio>

#include "pointact/core/clock.h"
#include "pointact/core/percentile.h"

namespace pointact::arm {

JitterSummary summarize_periods(const LoopStats& s) {
  JitterSummary j;
  j.count = std::min(s.period_count, s.periods_ns.size());
  if (j.count == 0) return j;
  std::vector<std::int64_t> v(s.periods_ns.begin(), s.periods_ns.begin() + static_cast<std::ptrdiff_t>(j.count));
  j.max_us = static_cast<double>(*std::max_element(v.begin(), v.end())) / 1e3;
  j.p99_us = static_cast<double>(core::percentile_in_place(v.data(), v.size(), 99)) / 1e3;
  j.p50_us = static_cast<double>(core::percentile_in_place(v.data(), v.size(), 50)) / 1e3;
  return j;
}

Status ArmLoop::create(const ExecutorConfig& config, dds_entity_t participant, double window_s,
                       std::unique_ptr<ArmLoop>* out) {
  std::unique_ptr<ArmLoop> loop(new ArmLoop());
  POINTACT_RETURN_IF_ERROR(Executor::create(config, &loop->exec_));
  // Request what the watchdog needs: pointactd offers a shorter deadline and lease (dds.md §3).
  POINTACT_RETURN_IF_ERROR(
      loop->chunk_rd_.create(participant, dds::LivenessQos{config.watchdog_ns, config.watchdog_ns}));
  const auto n = static_cast<std::size_t>(std::clamp(window_s, 1.0, 3600.0) * config.rate_hz);
  loop->stats_.periods_ns.assign(n, 0);
  *out = std::move(loop);
  return Status::ok();
}

void ArmLoop::log(const ArmLoopIo& io, const char* fmt, ...) {
  if (io.log == nullptr) return;
  char line[320];
  va_list ap;
  va_start(ap, fmt);
  std::vsnprintf(line, sizeof line, fmt, ap);
  va_end(ap);
  io.log(io.ctx, line);
}

void ArmLoop::run(const std::atomic<bool>* stop, const ArmLoopIo& io) {
  const auto period_ns = static_cast<std::int64_t>(1e9 / exec_.config().rate_hz);
  std::int64_t next_ns = core::monotonic_ns(), last_ns = 0;
  ExecState last_state = exec_.state();
  Setpoint sp;
  MeasuredPose measured;
  char detail[160];
  for (;;) {
    core::sleep_until_monotonic(next_ns);
    const TimePoint at{core::now_ns(), core::monotonic_ns()};
    if (last_ns != 0) {
      stats_.periods_ns[stats_.period_count % stats_.periods_ns.size()] = at.mono_ns - last_ns;
      ++stats_.period_count;
    }
    last_ns = at.mono_ns;
    next_ns += period_ns;
    if (next_ns < at.mono_ns) next_ns = at.mono_ns;  // overran: no burst of catch-up setpoints
    // Asked to stop: decelerate to a hold first (bounded by max_stop_time_s), then return.
    const bool stopping = stop->load(std::memory_order_acquire);
    if (stopping) exec_.shutdown();

    if (io.measure != nullptr && io.measure(io.ctx, &measured)) {
      const bool usable = exec_.set_measured(measured.p_base_m, measured.rotvec_rad, measured.gripper_width_m);
      if (!usable && !warned_pose_) {
        log(io,
            "executor: the arm's pose (%.3f, %.3f, %.3f) m is not finite or outside the workspace box: no "
            "setpoints until it is inside",
            measured.p_base_m[0], measured.p_base_m[1], measured.p_base_m[2]);
      }
      warned_pose_ = !usable;
    }
    dds_requested_incompatible_qos_status_t inc{};
    if (dds_get_requested_incompatible_qos_status(chunk_rd_.handle(), &inc) == DDS_RETCODE_OK &&
        inc.total_count_change > 0) {
      log(io,
          "executor: an action_chunk writer offers incompatible QoS (policy %u; its deadline or liveliness lease "
          "longer than watchdog_ms?): its chunks are not received",
          inc.last_policy_id);
    }
    dds_liveliness_changed_status_t live{};
    if (dds_get_liveliness_changed_status(chunk_rd_.handle(), &live) == DDS_RETCODE_OK) {
      if (live.alive_count < last_alive_) {
        ++stats_.liveliness_lost;
        exec_.on_source_lost(at);
        log(io, "executor: the action_chunk writer lost liveliness (pointactd gone?): stopping");
      }
      last_alive_ = live.alive_count;
    }
    while (chunk_rd_.take(chunk_.get())) {
      const ExecEvent e = exec_.on_chunk(*chunk_, at, detail, sizeof detail);
      if (e == ExecEvent::kNone) {
        if (chunk_->kind == static_cast<std::uint8_t>(msgs::ChunkKind::kMotion)) {
          await_seq_ = chunk_->seq;
          await_publish_ns_ = chunk_->publish_stamp_ns;
        }
      } else if (e != ExecEvent::kShutdown) {
        log(io, "executor: chunk %llu refused (%s): %s", static_cast<unsigned long long>(chunk_->seq),
            exec_event_name(e), detail);
      }
    }
    if (exec_.next(at, &sp)) {
      if (await_seq_ != 0 && sp.chunk_seq == await_seq_) {
        stats_.chunk_to_setpoint.add(sp.wall_ns - await_publish_ns_);
        await_seq_ = 0;
      }
      if (io.sink != nullptr) io.sink(io.ctx, sp);
    }
    if (exec_.state() != last_state) {
      if (exec_.state() == ExecState::kHolding) stats_.held_since_mono_ns = at.mono_ns;
      if (exec_.state() == ExecState::kStopping) {
        log(io, "executor: stopping (%s)", exec_event_name(exec_.last_stop()));
      } else {
        log(io, "executor: %s", exec_state_name(exec_.state()));
      }
      last_state = exec_.state();
    }
    if (stopping && exec_.state() != ExecState::kTracking && exec_.state() != ExecState::kStopping) break;
  }
}

}  // namespace pointact::arm
