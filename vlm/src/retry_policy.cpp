#include "pointact/vlm/retry_policy.h"

#include <algorithm>
#include <cmath>

namespace pointact::vlm {

bool retryable(const HttpResponse& r) {
  if (r.cancelled) return false;
  if (r.transport_error) return true;
  return r.status == 429 || (r.status >= 500 && r.status <= 599);
}

std::int64_t backoff_ns(const RetryPolicy& p, int attempt, double jitter01) {
  const double base = static_cast<double>(p.initial_backoff_ns) * std::ldexp(1.0, std::clamp(attempt - 1, 0, 30));
  const double capped = std::min(base, static_cast<double>(p.max_backoff_ns));
  return static_cast<std::int64_t>(capped * (0.5 + 0.5 * std::clamp(jitter01, 0.0, 1.0)));
}

}  // namespace pointact::vlm
