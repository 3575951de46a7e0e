// When the bridge tries a request again, and after how long: on connection errors, 429 and 5xx, with
// exponential backoff and jitter, up to a number of attempts; never on other 4xx (the request itself is
// wrong, and sending it again would be wrong again).
#pragma once

#include <cstdint>

#include "pointact/vlm/http_client.h"

namespace pointact::vlm {

struct RetryPolicy {
  int max_attempts = 4;
  std::int64_t initial_backoff_ns = 200'000'000;
  std::int64_t max_backoff_ns = 5'000'000'000;
};

/// A failed response worth repeating (not cancelled; transport error, 429 or 5xx).
bool retryable(const HttpResponse& r);
/// The wait before attempt `attempt` + 1 (attempt counts from 1): min(max, initial · 2^(attempt−1)),
/// scaled by `jitter01` ∈ [0, 1] into [½, 1] of it (so concurrent bridges do not retry in step).
std::int64_t backoff_ns(const RetryPolicy& p, int attempt, double jitter01);

}  // namespace pointact::vlm
