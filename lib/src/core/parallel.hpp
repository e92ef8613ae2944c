#pragma once
// One OpenMP parallel region per stage: dynamic scheduling, cancellation checked between items,
// progress reported by the calling thread (OpenMP's thread 0) as items finish. Private header.

#include <omp.h>

#include <algorithm>
#include <atomic>
#include <cstdint>
#include <cstdlib>
#include <vector>

#include "surfrec/core/context.hpp"
#include "surfrec/core/platform.hpp"

namespace surfrec::detail {

/// Starts OpenMP's threads, each with its malloc arena grown once, before the first stage.
/// Made inside a stage, a new thread's arena (an mmap) waited until the other thread's page faults
/// let go of the process's memory map: up to 20 ms on a virtual machine, in the middle of the sort.
/// A thread's own arena also grows by exactly what each allocation lacks, one mprotect (the same
/// lock) per page: one allocation of 3 MB (below the CLI's mmap threshold) and its release leave
/// the arena a free top of glibc's top pad (2 MB in the CLI), so the extraction's small vectors no
/// longer grow it page by page (hilbert at c = 0.5: 214 mprotect calls, now 2). The pages are not
/// touched. Nearly free when the threads already run.
inline void start_threads() {
  constexpr std::size_t kArenaGrowth = std::size_t{3} << 20;
#pragma omp parallel
  {
    void* volatile first = std::malloc(kArenaGrowth);
    std::free(first);
  }
}

/// Buffers from this size on are worth prefault().
constexpr std::size_t kPrefaultBytes = std::size_t{8} << 20;

/// Has every OpenMP thread populate a share of a large fresh buffer (platform::populate_pages, in
/// 2 MB pieces on 2 MB boundaries, one huge page each) before one thread fills it: the page
/// faults, mostly the kernel clearing pages, are then shared instead of all falling on the filling
/// thread (positions of 4M particles: 48 MB, 66 ms of clearing at 1 thread). Does nothing below
/// kPrefaultBytes, with one thread, or inside a parallel region.
inline void prefault(void* start, std::size_t bytes) {
  if (bytes < kPrefaultBytes || omp_get_max_threads() < 2 || omp_in_parallel()) return;
  constexpr std::uintptr_t kPiece = std::uintptr_t{2} << 20;
  const auto begin = reinterpret_cast<std::uintptr_t>(start), end = begin + bytes;
  const std::uintptr_t first_boundary = (begin + kPiece - 1) & ~(kPiece - 1);
  const auto pieces = static_cast<std::int64_t>((end - first_boundary + kPiece - 1) / kPiece) + 1;
#pragma omp parallel for schedule(dynamic, 1)
  for (std::int64_t k = 0; k < pieces; ++k) {  // piece 0: up to the first boundary
    const std::uintptr_t from = k == 0 ? begin : first_boundary + static_cast<std::uintptr_t>(k - 1) * kPiece;
    const std::uintptr_t to = std::min(k == 0 ? first_boundary : from + kPiece, end);
    if (to > from) platform::populate_pages(reinterpret_cast<void*>(from), to - from);
  }
}

/// A vector of n value-initialised elements whose pages prefault() populated first.
template <class Vector>
Vector prefaulted_vector(std::size_t n) {
  Vector v;
  v.reserve(n);
  prefault(v.data(), n * sizeof(typename Vector::value_type));
  v.resize(n);
  return v;
}

/// Runs body(state, i) for i in [0, n) in parallel, with one `State` per thread made by
/// make_state(). Skips the remaining items once ctx is cancelled and then throws Cancelled.
template <class MakeState, class Body>
void parallel_for(std::int64_t n, Context& ctx, MakeState&& make_state, Body&& body, int grain = 4) {
  // Items finished, counted per thread and published in batches (up to 64 items, fewer on short
  // loops so that progress still moves): one shared atomic update per item made two threads
  // barely faster than one on stages of microsecond items.
  const std::int64_t publish = std::clamp<std::int64_t>(n / (16 * std::int64_t{omp_get_max_threads()}), 1, 64);
  std::atomic<std::int64_t> finished{0};
  std::int64_t reported = 0;
#pragma omp parallel
  {
    auto state = make_state();
    const bool is_caller = omp_get_thread_num() == 0;
    std::int64_t pending = 0;
#pragma omp for schedule(dynamic, grain) nowait
    for (std::int64_t i = 0; i < n; ++i) {
      if (ctx.cancelled()) continue;
      body(state, i);
      if (++pending < publish) continue;
      const std::int64_t done = finished.fetch_add(pending, std::memory_order_relaxed) + pending;
      pending = 0;
      if (is_caller && done - reported >= publish) {
        ctx.advance(static_cast<std::uint64_t>(done - reported));
        reported = done;
      }
    }
    (void)pending;
  }
  ctx.throw_if_cancelled();
  if (n > reported) ctx.advance(static_cast<std::uint64_t>(n - reported));
}

/// parallel_for() where items next to each other share data: each thread starts on its own
/// contiguous share of [0, n) (thread t: the t-th of equal parts) and takes its items in order,
/// then helps with the others' remaining items, from their fronts. So a thread mostly reads what
/// it wrote for the neighbouring items (in its own cache), and no thread idles while items are
/// left. `grain` items are taken at a time.
template <class MakeState, class Body>
void parallel_for_contiguous(std::int64_t n, Context& ctx, MakeState&& make_state, Body&& body, int grain = 1) {
  const int threads = std::max(1, std::min<int>(omp_get_max_threads(), static_cast<int>(std::min<std::int64_t>(n, 64))));
  if (threads < 2 || omp_in_parallel()) return parallel_for(n, ctx, make_state, body, grain);
  struct alignas(64) Share {  // one cache line each: the counters are taken from by every thread
    std::atomic<std::int64_t> next;
    std::int64_t end;
  };
  std::vector<Share> shares(static_cast<std::size_t>(threads));
  for (int t = 0; t < threads; ++t) {
    shares[static_cast<std::size_t>(t)].next.store(n * t / threads, std::memory_order_relaxed);
    shares[static_cast<std::size_t>(t)].end = n * (t + 1) / threads;
  }
  const std::int64_t publish = std::clamp<std::int64_t>(n / (16 * std::int64_t{threads}), 1, 64);
  std::atomic<std::int64_t> finished{0};
  std::int64_t reported = 0;
#pragma omp parallel num_threads(threads)
  {
    auto state = make_state();
    const int me = omp_get_thread_num();
    std::int64_t pending = 0;
    for (int k = 0; k < threads; ++k) {
      Share& share = shares[static_cast<std::size_t>((me + k) % threads)];
      for (;;) {
        const std::int64_t first = share.next.fetch_add(grain, std::memory_order_relaxed);
        if (first >= share.end) break;
        const std::int64_t last = std::min(first + grain, share.end);
        for (std::int64_t i = first; i < last; ++i) {
          if (ctx.cancelled()) continue;
          body(state, i);
          ++pending;
        }
        if (pending < publish) continue;
        const std::int64_t done = finished.fetch_add(pending, std::memory_order_relaxed) + pending;
        pending = 0;
        if (me == 0 && done - reported >= publish) {
          ctx.advance(static_cast<std::uint64_t>(done - reported));
          reported = done;
        }
      }
    }
  }
  ctx.throw_if_cancelled();
  if (n > reported) ctx.advance(static_cast<std::uint64_t>(n - reported));
}

}  // namespace surfrec::detail
