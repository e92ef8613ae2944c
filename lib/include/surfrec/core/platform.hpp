#pragma once
/// \file
/// \brief The only place where operating-system specific calls live.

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
/// \brief True if standard output is an interactive terminal.
bool stdout_is_terminal();
/// \brief True if standard error is an interactive terminal.
bool stderr_is_terminal();

/// \brief Runs a shell command, captures its standard output, returns its exit status
/// (-1 if it could not be started).
int run_command(const std::string& command, std::string& output);
/// \brief Absolute path of the running executable (empty if unknown).
std::filesystem::path executable_path();

}  // namespace surfrec::platform
