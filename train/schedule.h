// Learning-rate schedule shared by both trainers: linear warm-up from 0 to the
// base rate over `warmup` steps, then cosine decay to zero at `total` steps.
#pragma once

#include <algorithm>
#include <cmath>
#include <numbers>

namespace prism::train {

inline double WarmupCosine(double base, long step, long warmup, long total) {
  if (warmup > 0 && step < warmup) return base * static_cast<double>(step + 1) / static_cast<double>(warmup);
  const double span = std::max(1L, total - warmup);
  const double progress = std::clamp(static_cast<double>(step - warmup) / span, 0.0, 1.0);
  return base * 0.5 * (1.0 + std::cos(std::numbers::pi * progress));
}

}  // namespace prism::train
