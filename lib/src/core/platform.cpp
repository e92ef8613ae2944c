// The one file with operating-system specific code (memory queries, terminal detection).
#include "surfrec/core/platform.hpp"

#include <algorithm>
#include <cstdio>
#include <cstdlib>
#include <string_view>

#if defined(_WIN32)
#ifndef NOMINMAX  // MinGW's libstdc++ config already defines it
#define NOMINMAX
#endif
#include <io.h>
#include <windows.h>
// psapi.h needs windows.h first.
#include <psapi.h>
#else
#include <dlfcn.h>
#include <sys/mman.h>
#include <sys/resource.h>
#include <sys/wait.h>
#include <unistd.h>

#include <fstream>
#include <string>
#endif

namespace surfrec::platform {

#if defined(_WIN32)

std::uint64_t peak_rss_bytes() {
  PROCESS_MEMORY_COUNTERS counters{};
  if (GetProcessMemoryInfo(GetCurrentProcess(), &counters, sizeof(counters))) return counters.PeakWorkingSetSize;
  return 0;
}
std::uint64_t current_rss_bytes() {
  PROCESS_MEMORY_COUNTERS counters{};
  if (GetProcessMemoryInfo(GetCurrentProcess(), &counters, sizeof(counters))) return counters.WorkingSetSize;
  return 0;
}
std::uint64_t physical_memory_bytes() {
  MEMORYSTATUSEX status{};
  status.dwLength = sizeof(status);
  if (GlobalMemoryStatusEx(&status)) return status.ullTotalPhys;
  return 0;
}
bool stdout_is_terminal() { return _isatty(_fileno(stdout)) != 0; }
bool stderr_is_terminal() { return _isatty(_fileno(stderr)) != 0; }

#else

namespace {
std::uint64_t status_field_kb(const char* field) {
  std::ifstream in("/proc/self/status");
  std::string line;
  const std::string prefix = std::string(field) + ":";
  while (std::getline(in, line))
    if (line.rfind(prefix, 0) == 0) return std::stoull(line.substr(prefix.size()));
  return 0;
}
}  // namespace

std::uint64_t peak_rss_bytes() {
  if (const std::uint64_t kb = status_field_kb("VmHWM")) return kb * 1024;
  rusage usage{};
  if (getrusage(RUSAGE_SELF, &usage) == 0) return static_cast<std::uint64_t>(usage.ru_maxrss) * 1024;
  return 0;
}
std::uint64_t current_rss_bytes() { return status_field_kb("VmRSS") * 1024; }
std::uint64_t physical_memory_bytes() {
  const long pages = sysconf(_SC_PHYS_PAGES), page_size = sysconf(_SC_PAGESIZE);
  return pages > 0 && page_size > 0 ? static_cast<std::uint64_t>(pages) * static_cast<std::uint64_t>(page_size) : 0;
}
bool stdout_is_terminal() { return isatty(fileno(stdout)) != 0; }
bool stderr_is_terminal() { return isatty(fileno(stderr)) != 0; }

#endif

int run_command(const std::string& command, std::string& output) {
#if defined(_WIN32)
  FILE* pipe = _popen(command.c_str(), "r");
#else
  FILE* pipe = popen(command.c_str(), "r");
#endif
  if (!pipe) return -1;
  char buffer[4096];
  std::size_t n;
  while ((n = std::fread(buffer, 1, sizeof buffer, pipe)) > 0) output.append(buffer, n);
#if defined(_WIN32)
  return _pclose(pipe);
#else
  const int status = pclose(pipe);
  return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
#endif
}

std::filesystem::path executable_path() {
#if defined(_WIN32)
  wchar_t buffer[32768];
  const DWORD n = GetModuleFileNameW(nullptr, buffer, 32768);
  return n > 0 && n < 32768 ? std::filesystem::path(std::wstring(buffer, n)) : std::filesystem::path();
#else
  std::error_code ec;
  auto p = std::filesystem::read_symlink("/proc/self/exe", ec);
  return ec ? std::filesystem::path() : p;
#endif
}

void* load_library(const std::filesystem::path& path, std::string& error) {
#if defined(_WIN32)
  // The plugin's own folder is searched for the libraries it links (OpenMesh's, OpenVDB's DLLs
  // beside it), not only the executable's.
  std::error_code ec;
  const std::filesystem::path full = std::filesystem::absolute(path, ec);
  if (ec) {
    error = "its path cannot be made absolute: " + ec.message();
    return nullptr;
  }
  HMODULE library = LoadLibraryExW(full.wstring().c_str(), nullptr, LOAD_WITH_ALTERED_SEARCH_PATH);
  if (!library) error = "LoadLibrary failed with error " + std::to_string(GetLastError());
  return reinterpret_cast<void*>(library);
#else
  void* library = dlopen(path.c_str(), RTLD_NOW | RTLD_LOCAL);
  if (!library) error = dlerror();
  return library;
#endif
}

void* library_symbol(void* library, const char* name) {
#if defined(_WIN32)
  return reinterpret_cast<void*>(GetProcAddress(reinterpret_cast<HMODULE>(library), name));
#else
  return dlsym(library, name);
#endif
}

void discard_pages(void* start, std::size_t bytes) {
#if defined(_WIN32)
  SYSTEM_INFO info;
  GetSystemInfo(&info);
  const std::size_t page = info.dwPageSize;
#else
  const auto page = static_cast<std::size_t>(sysconf(_SC_PAGESIZE));
#endif
  const auto first = (reinterpret_cast<std::uintptr_t>(start) + page - 1) / page * page;
  const auto last = (reinterpret_cast<std::uintptr_t>(start) + bytes) / page * page;
  if (last <= first) return;
  void* pages = reinterpret_cast<void*>(first);
#if defined(_WIN32)
  // The pages stay committed (no window in which they could not be committed again); their
  // contents become disposable, and unlocking pages that are not locked takes them out of the
  // working set (the call reports an error for that, which is expected).
  if (VirtualAlloc(pages, last - first, MEM_RESET, PAGE_READWRITE)) VirtualUnlock(pages, last - first);
#else
  madvise(pages, last - first, MADV_DONTNEED);
#endif
}

bool populate_pages(void* start, std::size_t bytes) {
#if defined(__linux__) && defined(MADV_POPULATE_WRITE)
  const auto page = static_cast<std::uintptr_t>(sysconf(_SC_PAGESIZE));
  const auto begin = reinterpret_cast<std::uintptr_t>(start);
  const std::uintptr_t first = (begin + page - 1) & ~(page - 1), last = (begin + bytes) & ~(page - 1);
  return last <= first || madvise(reinterpret_cast<void*>(first), last - first, MADV_POPULATE_WRITE) == 0;
#else
  (void)start;
  (void)bytes;
  return false;
#endif
}

void advise_huge_pages(void* start, std::size_t bytes) {
#if defined(__linux__) && defined(MADV_HUGEPAGE)
  constexpr std::uintptr_t huge = std::uintptr_t{2} << 20;
  const auto begin = reinterpret_cast<std::uintptr_t>(start);
  const std::uintptr_t first = (begin + huge - 1) & ~(huge - 1), last = (begin + bytes) & ~(huge - 1);
  if (last > first) madvise(reinterpret_cast<void*>(first), last - first, MADV_HUGEPAGE);
#else
  (void)start;
  (void)bytes;
#endif
}

#if defined(__SANITIZE_ADDRESS__) || defined(__SANITIZE_THREAD__)
#define SURFREC_SANITIZED_BUILD 1
#elif defined(__has_feature)
#if __has_feature(address_sanitizer) || __has_feature(thread_sanitizer) || __has_feature(memory_sanitizer)
#define SURFREC_SANITIZED_BUILD 1
#endif
#endif

bool tuned_allocator_restart_due() {
#if defined(__linux__) && defined(__GLIBC__) && !defined(SURFREC_SANITIZED_BUILD)
  if (const char* choice = std::getenv("SURFREC_MALLOC"); choice && std::string(choice) == "default") return false;
  // Present once we have restarted (or if the user chose): never restart twice.
  if (const char* given = std::getenv("GLIBC_TUNABLES");
      given && std::string_view(given).find("glibc.malloc.hugetlb") != std::string_view::npos)
    return false;
  std::ifstream thp("/sys/kernel/mm/transparent_hugepage/enabled");
  std::string modes;
  return std::getline(thp, modes) && modes.find("[never]") == std::string::npos;
#else
  return false;
#endif
}

void restart_with_tuned_allocator(char** argv) {
#if defined(__linux__) && defined(__GLIBC__) && !defined(SURFREC_SANITIZED_BUILD)
  if (argv == nullptr || argv[0] == nullptr || !tuned_allocator_restart_due()) return;
  const char* given = std::getenv("GLIBC_TUNABLES");
  const bool had_tunables = given != nullptr;
  const std::string original = given ? given : "";
  std::string tunables = original;
  tunables += std::string(tunables.empty() ? "" : ":") + "glibc.malloc.hugetlb=1";
  // The heap pad stays below the mmap threshold: a request that fits the heap's free top is served
  // from it, so with a larger pad arrays of several MB would come from the heap and stay resident
  // after they are freed, instead of being mappings of their own that go back at once.
  for (const char* setting : {"glibc.malloc.top_pad=2097152", "glibc.malloc.mmap_threshold=4194304"}) {
    const std::string_view key(setting, std::string_view(setting).find('='));
    if (tunables.find(key) == std::string::npos) tunables += std::string(":") + setting;  // else the user's value wins
  }
  if (setenv("GLIBC_TUNABLES", tunables.c_str(), 1) != 0) return;
  execv("/proc/self/exe", argv);
  // Still here: the restart failed (no /proc, say); run as we are, with the environment as it was.
  if (had_tunables) setenv("GLIBC_TUNABLES", original.c_str(), 1);
  else unsetenv("GLIBC_TUNABLES");
#else
  (void)argv;
#endif
}

namespace {
std::uint64_t environment_megabytes(const char* name) {
  const char* text = std::getenv(name);
  if (!text || !*text) return 0;
  char* end = nullptr;
  const unsigned long long value = std::strtoull(text, &end, 10);
  return end && *end == '\0' ? value : 0;  // Slurm gives plain MB
}
}  // namespace

std::uint64_t default_memory_budget_bytes() {
  std::uint64_t total = environment_megabytes("SLURM_MEM_PER_NODE") << 20;
  if (total == 0) {
    const std::uint64_t per_cpu = environment_megabytes("SLURM_MEM_PER_CPU"), cpus = environment_megabytes("SLURM_CPUS_ON_NODE");
    total = (per_cpu * (cpus ? cpus : 1)) << 20;
  }
  if (total == 0) total = physical_memory_bytes();
  if (total == 0) total = std::uint64_t{4} << 30;
  return std::max<std::uint64_t>(total / 10 * 8, std::uint64_t{256} << 20);
}

bool reset_peak_rss() {
#if defined(_WIN32)
  return false;  // the peak working set cannot be reset
#elif defined(__linux__)
  std::ofstream clear("/proc/self/clear_refs");
  if (!clear) return false;
  clear << "5";  // 5: reset the peak resident set size (VmHWM), nothing else
  clear.flush();
  return static_cast<bool>(clear);
#else
  return false;
#endif
}

long long process_id() {
#if defined(_WIN32)
  return static_cast<long long>(GetCurrentProcessId());
#else
  return static_cast<long long>(getpid());
#endif
}

}  // namespace surfrec::platform
