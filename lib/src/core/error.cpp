#include "surfrec/core/error.hpp"

#include "surfrec/io/file_util.hpp"

namespace surfrec {

namespace {
std::string io_message(const std::filesystem::path& path, const std::string& problem,
                       std::optional<std::uint64_t> offset, const char* unit) {
  std::string msg = io::display(path);
  if (offset) msg += std::string(" (") + unit + " " + std::to_string(*offset) + ")";
  return msg + ": " + problem;
}
}  // namespace

IoError::IoError(std::filesystem::path path, const std::string& problem, std::optional<std::uint64_t> offset)
    : IoError(path, io_message(path, problem, offset, "byte"), offset, 0) {}

IoError::IoError(std::filesystem::path path, const std::string& message, std::optional<std::uint64_t> offset, int)
    : Error(message), path_(std::move(path)), offset_(offset) {}

IoError IoError::at_line(std::filesystem::path path, const std::string& problem, std::uint64_t line) {
  return IoError(path, io_message(path, problem, line, "line"), std::nullopt, 0);
}

ConfigError::ConfigError(std::string pointer, const std::string& problem)
    : Error((pointer.empty() ? std::string("config") : pointer) + ": " + problem), pointer_(std::move(pointer)) {}

}  // namespace surfrec
