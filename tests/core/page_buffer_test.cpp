// PageBuffer and platform::discard_pages: buffers moved without copies, whose discarded pages stay
// usable (and read as zeros on Linux), with the values around them kept.
#include <doctest/doctest.h>

#include <cstdint>
#include <utility>

#include "core/page_buffer.hpp"

using surfrec::detail::PageBuffer;

TEST_CASE("page buffer: writable, moved without copies") {
  PageBuffer<std::uint32_t> empty;
  CHECK(empty.empty());
  CHECK(empty.data() == nullptr);
  const std::size_t n = (std::size_t{5} << 20) / sizeof(std::uint32_t) + 3;  // not whole pages
  PageBuffer<std::uint32_t> a(n);
  REQUIRE(a.size() == n);
  REQUIRE(a.data() != nullptr);
  for (std::size_t i = 0; i < n; ++i) a[i] = static_cast<std::uint32_t>(i) | 1u;
  const std::uint32_t* before = a.data();
  PageBuffer<std::uint32_t> b(std::move(a));
  CHECK(a.empty());
  CHECK(b.data() == before);
  a = std::move(b);
  CHECK(a.data() == before);
  CHECK(a[n - 1] == (static_cast<std::uint32_t>(n - 1) | 1u));
}

TEST_CASE("page buffer: discarded whole pages read as zeros (Linux), the rest is kept, and all stays writable") {
  for (const std::size_t n : {std::size_t{1} << 20, std::size_t{3} << 14}) {  // 4 MB and 192 KB
    CAPTURE(n);
    PageBuffer<std::uint32_t> a(n);
    for (std::size_t i = 0; i < n; ++i) a[i] = 7;
    const std::size_t first = 1000, last = n - 1000;  // not page boundaries: only the whole pages inside go
    a.discard(first, last);
    std::size_t kept_outside = 0, zero_inside = 0, other_inside = 0;
    for (std::size_t i = 0; i < n; ++i) {
      if (i < first || i >= last) kept_outside += a[i] == 7;
      else if (a[i] == 0) ++zero_inside;
      else other_inside += a[i] != 7;
    }
    CHECK(kept_outside == n - (last - first));  // values outside the range are untouched
#if defined(__linux__)
    CHECK(other_inside == 0);  // inside: zero where a whole page went, else as written
    CHECK(zero_inside > (last - first) / 2);
#else
    (void)other_inside;  // elsewhere the discarded values are unspecified
    (void)zero_inside;
#endif
    for (std::size_t i = first; i < last; ++i) a[i] = 9;  // usable again
    std::size_t nines = 0;
    for (std::size_t i = first; i < last; ++i) nines += a[i] == 9;
    CHECK(nines == last - first);
    a.discard(0, 0);  // empty ranges and ranges past the end do nothing
    a.discard(5, n + 1);
    CHECK(a[6] == 7);
  }
}
