// Finiteness of a run of doubles: every pose, width and statistic pointact takes from outside is
// checked with it before it is used.
#pragma once

#include <cmath>

namespace pointact::core {

inline bool all_finite(const double* v, int n) {
  for (int i = 0; i < n; ++i) {
    if (!std::isfinite(v[i])) return false;
  }
  return true;
}

}  // namespace pointact::core
