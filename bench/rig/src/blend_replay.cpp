#include "pointact/rig/blend_replay.h"

#include <Eigen/Core>
#include <algorithm>

namespace pointact::rig {

BoundaryAccel replay_boundary_accel(const arm::ExecutorConfig& config, const double* p0, const double* w0, double g0,
                                    const std::vector<RecordedChunk>& chunks, double window_s) {
  BoundaryAccel out;
  arm::Executor ex;
  if (chunks.empty() || !arm::Executor::create(config, &ex).is_ok()) return out;
  ex.set_measured(p0, w0, g0);
  const auto period_ns = static_cast<std::int64_t>(1e9 / config.rate_hz);
  const double dt = static_cast<double>(period_ns) / 1e9;
  const arm::TimePoint start = chunks.front().at;
  std::int64_t end_mono = start.mono_ns;
  for (const RecordedChunk& c : chunks) {
    end_mono = std::max(end_mono, c.at.mono_ns + static_cast<std::int64_t>(c.chunk.horizon * c.chunk.dt_s * 1e9));
  }
  std::size_t next = 0;
  Eigen::Vector3d p_prev2 = Eigen::Vector3d::Zero(), p_prev = Eigen::Vector3d::Zero();
  int have = 0;
  std::int64_t boundary_mono = -1;
  double boundary_peak = 0, sum_peaks = 0;
  arm::Setpoint sp;
  for (std::int64_t t = start.mono_ns; t <= end_mono; t += period_ns) {
    const arm::TimePoint at{start.wall_ns + (t - start.mono_ns), t};
    while (next < chunks.size() && chunks[next].at.mono_ns <= t) {
      const bool replacing = ex.state() == arm::ExecState::kTracking;
      const bool motion = chunks[next].chunk.kind == static_cast<std::uint8_t>(msgs::ChunkKind::kMotion);
      if (ex.on_chunk(chunks[next].chunk, at) == arm::ExecEvent::kNone && motion && replacing) {
        if (boundary_mono >= 0) sum_peaks += boundary_peak, ++out.boundaries;
        boundary_mono = t;
        boundary_peak = 0;
      }
      ++next;
    }
    if (!ex.next(at, &sp)) continue;
    const Eigen::Vector3d p(sp.p_base_m[0], sp.p_base_m[1], sp.p_base_m[2]);
    if (have >= 2 && boundary_mono >= 0 && static_cast<double>(t - boundary_mono) / 1e9 <= window_s) {
      const double a = (p - 2 * p_prev + p_prev2).norm() / (dt * dt);
      boundary_peak = std::max(boundary_peak, a);
      out.peak_mps2 = std::max(out.peak_mps2, a);
    }
    p_prev2 = p_prev;
    p_prev = p;
    have = std::min(have + 1, 2);
  }
  if (boundary_mono >= 0) sum_peaks += boundary_peak, ++out.boundaries;
  out.mean_peak_mps2 = out.boundaries > 0 ? sum_peaks / out.boundaries : 0;
  out.limited = ex.stats().limited_setpoints;
  return out;
}

}  // namespace pointact::rig
