#include <doctest/doctest.h>

#include <algorithm>
#include <atomic>
#include <cstdint>
#include <vector>

#include "core/parallel.hpp"
#include "surfrec/core/context.hpp"
#include "surfrec/core/error.hpp"

using namespace surfrec;

TEST_CASE("Context: cancellation is observed and reported as Cancelled") {
  Context ctx;
  CHECK_FALSE(ctx.cancelled());
  CHECK_NOTHROW(ctx.throw_if_cancelled());
  ctx.request_cancel();
  CHECK(ctx.cancelled());
  CHECK_THROWS_AS(ctx.throw_if_cancelled(), Cancelled);
}

TEST_CASE("IoError names the file, the offset or the line") {
  const IoError a("dir/frame_3.bgeo", "file ends early", 1234);
  CHECK(std::string(a.what()) == "dir/frame_3.bgeo (byte 1234): file ends early");
  const IoError b = IoError::at_line("c.json", "invalid JSON", 7);
  CHECK(std::string(b.what()) == "c.json (line 7): invalid JSON");
  const ConfigError c("/kernel/type", "unknown type");
  CHECK(std::string(c.what()) == "/kernel/type: unknown type");
}

namespace {
// Counts the progress it is given; `advance` comes from the calling thread only.
struct CountingContext : surfrec::Context {
  std::uint64_t advanced = 0;
  void advance(std::uint64_t done) override { advanced += done; }
};
}  // namespace

TEST_CASE("parallel_for_contiguous runs every item once, reports them all and stops when cancelled") {
  for (const std::int64_t n : {0, 1, 2, 3, 17, 1000, 100003})
    for (const int grain : {1, 4, 64}) {
      CAPTURE(n);
      CAPTURE(grain);
      std::vector<std::atomic<int>> runs(static_cast<std::size_t>(n));
      CountingContext ctx;
      surfrec::detail::parallel_for_contiguous(
          n, ctx, [] { return 0; }, [&](int&, std::int64_t i) { runs[static_cast<std::size_t>(i)].fetch_add(1); }, grain);
      CHECK(std::all_of(runs.begin(), runs.end(), [](const std::atomic<int>& r) { return r.load() == 1; }));
      CHECK(ctx.advanced == static_cast<std::uint64_t>(n));
    }
  CountingContext cancelling;
  std::atomic<std::int64_t> done{0};
  CHECK_THROWS_AS(surfrec::detail::parallel_for_contiguous(
                      100000, cancelling, [] { return 0; },
                      [&](int&, std::int64_t) {
                        if (done.fetch_add(1) == 100) cancelling.request_cancel();
                      }),
                  surfrec::Cancelled);
  CHECK(done.load() < 100000);
}
