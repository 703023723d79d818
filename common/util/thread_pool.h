// ParallelFor: run fn(i, worker) for i in [0, n) on `threads` threads.
//
// Work is handed out by an atomic counter, so which thread runs which index
// varies; callers keep results deterministic by writing result i to slot i and
// by deriving every random draw from i, never from the worker id. The worker id
// (0 .. threads-1) only selects per-thread scratch (a Task clone, a planner).
#pragma once

#include <atomic>
#include <functional>
#include <thread>
#include <vector>

namespace prism {

inline void ParallelFor(int n, int threads, const std::function<void(int index, int worker)>& fn) {
  if (threads <= 1 || n <= 1) {
    for (int i = 0; i < n; ++i) fn(i, 0);
    return;
  }
  std::atomic<int> next{0};
  std::vector<std::thread> pool;
  const int t = std::min(threads, n);
  pool.reserve(t);
  for (int w = 0; w < t; ++w)
    pool.emplace_back([&, w] {
      for (int i = next.fetch_add(1); i < n; i = next.fetch_add(1)) fn(i, w);
    });
  for (auto& th : pool) th.join();
}

}  // namespace prism
