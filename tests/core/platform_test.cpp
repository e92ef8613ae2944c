#include <doctest/doctest.h>

#include <algorithm>
#include <cstdint>
#include <cstdlib>
#include <fstream>
#include <string>
#include <vector>

#include "core/parallel.hpp"
#include "surfrec/core/platform.hpp"

using namespace surfrec;

namespace {

#if defined(__SANITIZE_ADDRESS__) || defined(__SANITIZE_THREAD__)
constexpr bool kSanitized = true;
#elif defined(__has_feature)
#if __has_feature(address_sanitizer) || __has_feature(thread_sanitizer)
constexpr bool kSanitized = true;
#else
constexpr bool kSanitized = false;
#endif
#else
constexpr bool kSanitized = false;
#endif

// The value after "key=" on its own line of the probe's output.
std::string field(const std::string& output, const std::string& key) {
  const auto at = output.find(key + "=");
  REQUIRE(at != std::string::npos);
  const auto start = at + key.size() + 1;
  return output.substr(start, output.find('\n', start) - start);
}

std::string run_probe(const std::string& environment) {
  std::string output;
  const int status = platform::run_command("env -u GLIBC_TUNABLES -u SURFREC_MALLOC " + environment + " '" +
                                               std::string(SURFREC_ALLOCATOR_PROBE) + "' one 'two words' 2>&1",
                                           output);
  INFO(output);
  REQUIRE(status == 0);
  return output;
}

bool transparent_huge_pages_on() {
  std::ifstream thp("/sys/kernel/mm/transparent_hugepage/enabled");
  std::string modes;
  return std::getline(thp, modes) && modes.find("[never]") == std::string::npos;
}

}  // namespace

#if defined(__linux__) && defined(__GLIBC__)
TEST_CASE("restart_with_tuned_allocator restarts once with huge-page malloc and the same arguments") {
  if (kSanitized || !transparent_huge_pages_on()) {
    const std::string out = run_probe("");
    CHECK(field(out, "tunables") == "(unset)");  // nothing to gain: runs as it is
    return;
  }
  const std::string out = run_probe("");
  INFO(out);
  CHECK(field(out, "args") == "one|two words");
  CHECK(field(out, "tunables") ==
        "glibc.malloc.hugetlb=1:glibc.malloc.top_pad=2097152:glibc.malloc.mmap_threshold=4194304");
  // The kernel backed (part of) the touched 64 MB with 2 MB pages.
  CHECK(std::stol(field(out, "anon_huge_kb")) >= 2048);

  // The user's own tunables are kept, theirs win where they overlap.
  const std::string mine = run_probe("GLIBC_TUNABLES=glibc.malloc.top_pad=4096");
  CHECK(field(mine, "tunables") == "glibc.malloc.top_pad=4096:glibc.malloc.hugetlb=1:glibc.malloc.mmap_threshold=4194304");

  // Opting out, either way: no restart, no huge pages from malloc.
  const std::string off = run_probe("SURFREC_MALLOC=default");
  CHECK(field(off, "tunables") == "(unset)");
  const std::string chosen = run_probe("GLIBC_TUNABLES=glibc.malloc.hugetlb=0");
  CHECK(field(chosen, "tunables") == "glibc.malloc.hugetlb=0");
  CHECK(field(chosen, "args") == "one|two words");
}
#else
TEST_CASE("restart_with_tuned_allocator returns and leaves the environment alone on this system") {
  const char* before = std::getenv("GLIBC_TUNABLES");
  const std::string saved = before ? before : "(unset)";
  char name[] = "surfrec";
  char* argv[] = {name, nullptr};
  platform::restart_with_tuned_allocator(argv);  // no glibc here: nothing to tune
  const char* after = std::getenv("GLIBC_TUNABLES");
  CHECK(std::string(after ? after : "(unset)") == saved);
}
#endif

TEST_CASE("populate_pages backs a buffer without changing it; prefaulted_vector is zero-filled") {
  std::vector<std::uint32_t> buffer;
  buffer.reserve(std::size_t{4} << 20);  // 16 MB, a mapping of its own: fresh pages
  buffer.resize(1000);
  for (std::uint32_t i = 0; i < buffer.size(); ++i) buffer[i] = i * 2654435761u;
  const bool populated = platform::populate_pages(buffer.data(), buffer.capacity() * sizeof(std::uint32_t));
#if defined(__linux__)
  CHECK(populated);  // MADV_POPULATE_WRITE: Linux 5.14 and later
#else
  CHECK_FALSE(populated);
#endif
  for (std::uint32_t i = 0; i < buffer.size(); ++i) REQUIRE(buffer[i] == i * 2654435761u);
  CHECK(platform::populate_pages(buffer.data(), 0) == populated);

  const auto zeros = surfrec::detail::prefaulted_vector<std::vector<float>>(std::size_t{3} << 20);  // 12 MB
  REQUIRE(zeros.size() == std::size_t{3} << 20);
  CHECK(std::all_of(zeros.begin(), zeros.end(), [](float v) { return v == 0.0f; }));
  CHECK(surfrec::detail::prefaulted_vector<std::vector<float>>(0).empty());
}
