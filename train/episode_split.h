// The episode-level train/validation split every trainer uses: episodes shuffled by a
// seeded std::mt19937_64, the first round(val_fraction * episodes) (at least 1 when
// there are 2 or more) are validation. train-wm and train-predictor share it, so stage 2
// keeps stage 1's validation episodes unseen when given stage 1's seed.
#pragma once

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <numeric>
#include <random>
#include <vector>

namespace prism::train {

inline std::vector<bool> ValidationEpisodes(int64_t episodes, double val_fraction, uint64_t seed) {
  std::vector<int64_t> order(episodes);
  std::iota(order.begin(), order.end(), 0);
  std::mt19937_64 rng(seed ^ 0x5A17ull);
  std::shuffle(order.begin(), order.end(), rng);
  const int64_t n_val =
      std::max<int64_t>(episodes > 1 ? 1 : 0, static_cast<int64_t>(std::llround(val_fraction * episodes)));
  std::vector<bool> is_val(episodes, false);
  for (int64_t i = 0; i < n_val && i < episodes; ++i) is_val[order[i]] = true;
  return is_val;
}

}  // namespace prism::train
