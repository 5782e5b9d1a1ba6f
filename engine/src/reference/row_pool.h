// The scalar renderer's threads: rows handed out one at a time from a shared counter, so
// uneven rows balance.
#pragma once

#include <algorithm>
#include <atomic>
#include <cstdint>
#include <exception>
#include <mutex>
#include <thread>
#include <vector>

#include "volcast/error.h"
#include "volcast/renderer.h"

namespace volcast::reference {

inline int worker_count(const RenderSettings& settings) {
  if (settings.threads > 0) return settings.threads;
  return int(std::max(1u, std::thread::hardware_concurrency()));
}

// Calls `row(py)` (returning the row's samples) for every py in [0, height) on `workers`
// threads and returns the samples' sum. Progress is reported per row, serialised. The first
// exception of any worker (a progress callback that throws, say) stops the others and is
// rethrown here, instead of terminating the process; `cancel` stops them between rows.
template <class RowFn>
std::uint64_t run_rows(int height, int workers, const ProgressFn& progress, const std::atomic<bool>& cancel, RowFn&& row) {
  std::atomic<int> next_row{0};
  std::atomic<std::uint64_t> samples{0};
  std::mutex progress_mutex;
  int rows_done = 0;
  std::exception_ptr failure;
  std::atomic<bool> failed{false};
  auto work = [&] {
    try {
      std::uint64_t mine = 0;
      for (int py = next_row++; py < height && !cancel && !failed; py = next_row++) {
        mine += row(py);
        if (progress) {
          std::lock_guard<std::mutex> lock(progress_mutex);
          progress(double(++rows_done) / height);
        }
      }
      samples += mine;
    } catch (...) {
      std::lock_guard<std::mutex> lock(progress_mutex);
      if (!failure) failure = std::current_exception();
      failed = true;
    }
  };
  std::vector<std::thread> pool;
  try {
    for (int w = 1; w < workers; ++w) pool.emplace_back(work);
  } catch (...) {
    failed = true;  // could not start a thread: stop the ones running, then report
    for (auto& t : pool) t.join();
    throw RuntimeError("cannot start the scalar renderer's worker threads");
  }
  work();
  for (auto& t : pool) t.join();
  if (failure) std::rethrow_exception(failure);
  return samples;
}

}  // namespace volcast::reference
