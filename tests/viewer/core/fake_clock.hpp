#pragma once
// A clock the test advances by hand, for the debounce tests.

#include <chrono>
#include <memory>

namespace surfrec::test {

struct FakeClock {
  std::shared_ptr<std::chrono::steady_clock::time_point> now =
      std::make_shared<std::chrono::steady_clock::time_point>(std::chrono::steady_clock::time_point{} + std::chrono::hours(1));
  void advance(std::chrono::milliseconds d) const { *now += d; }
  auto function() const {
    auto t = now;
    return [t] { return *t; };
  }
};

}  // namespace surfrec::test
