#pragma once
/// \file
/// \brief The only place where operating-system specific calls live.

#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <string>

namespace surfrec::platform {

/// \brief Peak resident memory of this process so far, in bytes (0 if unknown).
std::uint64_t peak_rss_bytes();
/// \brief Current resident memory of this process, in bytes (0 if unknown).
std::uint64_t current_rss_bytes();
/// \brief Physical memory of the machine, in bytes (0 if unknown).
std::uint64_t physical_memory_bytes();
/// \brief The memory a reconstruction may use when the configuration does not say: 80 % of the
/// memory of the Slurm job this process runs in (SLURM_MEM_PER_NODE, or SLURM_MEM_PER_CPU times
/// SLURM_CPUS_ON_NODE, in MB), else of the machine's physical memory; at least 256 MB.
std::uint64_t default_memory_budget_bytes();
/// \brief True if standard output is an interactive terminal.
bool stdout_is_terminal();
/// \brief True if standard error is an interactive terminal.
bool stderr_is_terminal();

/// \brief Runs a shell command, captures its standard output, returns its exit status
/// (-1 if it could not be started).
int run_command(const std::string& command, std::string& output);
/// \brief Absolute path of the running executable (empty if unknown).
std::filesystem::path executable_path();

/// \brief Loads a shared library (a plugin) and returns its handle, or nullptr with the system's
/// reason in `error`. Libraries stay loaded until the process ends.
void* load_library(const std::filesystem::path& path, std::string& error);
/// \brief The address of an exported C function of a loaded library, or nullptr.
void* library_symbol(void* library, const char* name);

/// \brief Gives back the memory of the whole pages within [start, start + bytes) of an allocated
/// buffer while keeping the range usable: its contents are lost (Linux: it reads as zeros;
/// Windows: unspecified), and it is resident again only where it is written. The caller owns the
/// range; heap memory is fine, since only pages entirely inside the range are touched.
void discard_pages(void* start, std::size_t bytes);

/// \brief Asks for the whole 2 MB pages within [start, start + bytes) to be backed by huge pages
/// when first touched (Linux: `madvise(MADV_HUGEPAGE)`, which transparent huge pages in mode
/// `madvise` or `always` honour; elsewhere nothing). For large arrays filled once from start to
/// end: a 4 KB page fault costs as much as writing tens of kilobytes, so first-touching such an
/// array is mostly faults; with 2 MB pages it is mostly the writing. Each huge page is resident
/// whole once touched, so an array's last page may hold up to 2 MB it does not use. The advice
/// stays with the address range: where the allocator reuses it after the array is freed (heap
/// memory rather than a mapping of its own), later allocations there get huge pages too.
void advise_huge_pages(void* start, std::size_t bytes);

/// \brief Backs the whole pages within [start, start + bytes) with memory now, as writing them
/// would (Linux 5.14+: `madvise(MADV_POPULATE_WRITE)`; the contents stay as they are, zero for
/// fresh memory); false where the system cannot (elsewhere: always). For a large buffer about to
/// be filled by one thread: several threads populating parts of it first share the page faults,
/// which a virtual machine makes costly (the kernel clears every page it hands out).
bool populate_pages(void* start, std::size_t bytes);

/// \brief Restarts the program once with the C allocator tuned for a reconstruction's large,
/// short-lived buffers, if that helps on this system; returns if it does not.
///
/// On Linux with glibc, a frame's memory is mostly touched once: with 4 KB pages every page costs a
/// fault (a third of a small frame's time in a virtual machine). The restarted process runs with
/// `GLIBC_TUNABLES` asking malloc for transparent huge pages (`glibc.malloc.hugetlb=1`), a 2 MB
/// heap pad and a 4 MB mmap threshold: arrays from 4 MB up, such as the particles freed once the
/// level set has its own copy, are mappings of their own and go back to the system when freed
/// (see docs/benchmarks.md). The pad must stay below the threshold: a request that fits the
/// heap's free top is served from it, and such an array would then stay resident after it is
/// freed. Settings the user already gave in `GLIBC_TUNABLES` are kept; nothing happens if they
/// name `glibc.malloc.hugetlb`, if `SURFREC_MALLOC=default` is set, if transparent huge pages are
/// off, in sanitizer builds and on other systems. Call it first in `main`, before any thread starts
/// or anything is printed; `argv` is passed on unchanged.
void restart_with_tuned_allocator(char** argv);

/// \brief True if restart_with_tuned_allocator() would restart now (false in the restarted
/// process, with `SURFREC_MALLOC=default`, with `glibc.malloc.hugetlb` given, without transparent
/// huge pages, in sanitizer builds and on other systems): lets a caller skip work that only
/// decides whether to restart.
bool tuned_allocator_restart_due();

/// \brief The calling process's id (to tell a forked child from its parent).
long long process_id();

/// \brief Resets the process's resident-memory high-water mark to its current resident memory, so
/// that peak_rss_bytes() afterwards is the peak since this call.
///
/// Linux: writes "5" to `/proc/self/clear_refs`, which resets VmHWM (the figure peak_rss_bytes()
/// reads; the high-water mark then includes the process's baseline, i.e. whatever stays resident).
/// Returns false where that is unsupported (other systems, or `/proc` not writable); there
/// peak_rss_bytes() stays the running maximum of the whole process.
bool reset_peak_rss();

}  // namespace surfrec::platform
