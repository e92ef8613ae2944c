#pragma once
// Wall-clock seconds for stage timings. Private header.

#include <chrono>

namespace surfrec::detail {

/// Seconds from `start` until now (steady clock).
inline double seconds_since(std::chrono::steady_clock::time_point start) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
}

}  // namespace surfrec::detail
