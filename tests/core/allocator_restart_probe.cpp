// Test helper for platform_test.cpp: restarts itself like the CLI does, then reports its arguments,
// GLIBC_TUNABLES and how much of a freshly touched 64 MB buffer the kernel backed with huge pages.
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <string>

#include "surfrec/core/platform.hpp"

int main(int argc, char** argv) {
  surfrec::platform::restart_with_tuned_allocator(argv);
  std::printf("args=");
  for (int i = 1; i < argc; ++i) std::printf("%s%s", i > 1 ? "|" : "", argv[i]);
  const char* tunables = std::getenv("GLIBC_TUNABLES");
  std::printf("\ntunables=%s\n", tunables ? tunables : "(unset)");
  const std::size_t bytes = std::size_t{64} << 20;
  auto* buffer = static_cast<char*>(std::malloc(bytes));
  if (!buffer) return 1;
  std::memset(buffer, 1, bytes);
  long huge_kb = -1;
  std::ifstream rollup("/proc/self/smaps_rollup");
  for (std::string line; std::getline(rollup, line);)
    if (line.rfind("AnonHugePages:", 0) == 0) huge_kb = std::strtol(line.c_str() + 14, nullptr, 10);
  std::printf("anon_huge_kb=%ld\nchecksum=%d\n", huge_kb, buffer[bytes / 2] + buffer[bytes - 1]);
  std::free(buffer);
  return 0;
}
