#include <doctest/doctest.h>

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
