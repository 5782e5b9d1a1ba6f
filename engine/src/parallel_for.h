// The host builders' threads (the gradients, block ranges, uniform blocks, skip distances and
// half floats a first frame derives, docs/performance.md): [0, count) cut into contiguous
// chunks handed out from a shared counter. Each output element is written by one thread
// from the same inputs in the same order as on one thread, so the results are the same bits
// on any number of threads.
#pragma once

#include <algorithm>
#include <atomic>
#include <cstdint>
#include <exception>
#include <mutex>
#include <thread>
#include <vector>

namespace volcast {

// The threads a host builder uses for `threads` <= 0: the machine's
inline int host_threads(int threads = 0) {
  if (threads > 0) return threads;
  return int(std::max(1u, std::thread::hardware_concurrency()));
}

// Calls fn(begin, end) over contiguous chunks covering [0, count), each of at least `grain`
// items (but the last), on up to host_threads(threads) threads (the caller's among them).
// The first exception of any chunk stops the others and is rethrown here; a thread that
// cannot start leaves its chunks to the others.
template <class Fn>
void parallel_for(std::uint64_t count, Fn&& fn, int threads = 0, std::uint64_t grain = 1) {
  if (count == 0) return;
  grain = std::max<std::uint64_t>(grain, 1);
  const std::uint64_t most = (count + grain - 1) / grain;
  const int workers = int(std::min<std::uint64_t>(std::uint64_t(host_threads(threads)), most));
  if (workers <= 1) {
    fn(std::uint64_t(0), count);
    return;
  }
  // A few chunks a worker, so that uneven chunks balance
  const std::uint64_t chunks = std::min<std::uint64_t>(most, std::uint64_t(workers) * 4);
  const std::uint64_t size = (count + chunks - 1) / chunks;
  std::atomic<std::uint64_t> next{0};
  std::atomic<bool> failed{false};
  std::exception_ptr failure;
  std::mutex failure_mutex;
  auto work = [&] {
    try {
      for (std::uint64_t c = next++; c < chunks && !failed; c = next++) {
        const std::uint64_t begin = c * size;
        if (begin >= count) break;
        fn(begin, std::min(count, begin + size));
      }
    } catch (...) {
      const std::lock_guard<std::mutex> lock(failure_mutex);
      if (!failure) failure = std::current_exception();
      failed = true;
    }
  };
  std::vector<std::thread> pool;
  for (int w = 1; w < workers; ++w) {
    try {
      pool.emplace_back(work);
    } catch (...) {
      break;  // fewer threads: the chunks are shared among those that started
    }
  }
  work();
  for (std::thread& t : pool) t.join();
  if (failure) std::rethrow_exception(failure);
}

}  // namespace volcast
