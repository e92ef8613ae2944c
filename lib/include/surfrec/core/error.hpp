#pragma once
/// \file
/// \brief The exception hierarchy every surfrec function reports failures with.

#include <cstdint>
#include <filesystem>
#include <optional>
#include <stdexcept>
#include <string>

namespace surfrec {

/// \brief Base of all surfrec errors; `what()` is a complete sentence meant for a person.
/// \ingroup core
class Error : public std::runtime_error {
 public:
  explicit Error(const std::string& message) : std::runtime_error(message) {}
};

/// \brief A file could not be opened, read or written, or its content is malformed.
///
/// The message names the file and, where known, the byte offset (binary data) or
/// line (text data) where the problem was found.
/// \ingroup core
class IoError : public Error {
 public:
  /// \param path   the file concerned
  /// \param problem what is wrong, e.g. "file ends after 12 of 36 bytes of particle 7"
  /// \param offset byte offset in the (decompressed) data, if it applies
  IoError(std::filesystem::path path, const std::string& problem,
          std::optional<std::uint64_t> offset = std::nullopt);
  /// \brief Same, with a 1-based line number for text formats.
  static IoError at_line(std::filesystem::path path, const std::string& problem, std::uint64_t line);

  const std::filesystem::path& path() const { return path_; }
  std::optional<std::uint64_t> offset() const { return offset_; }

 private:
  IoError(std::filesystem::path path, const std::string& message, std::optional<std::uint64_t> offset,
          int /*tag*/);
  std::filesystem::path path_;
  std::optional<std::uint64_t> offset_;
};

/// \brief A configuration value is unknown, of the wrong type or out of range.
/// The message starts with the JSON pointer of the offending key (e.g. `/kernel/type`).
/// \ingroup core
class ConfigError : public Error {
 public:
  ConfigError(std::string pointer, const std::string& problem);
  const std::string& pointer() const { return pointer_; }

 private:
  std::string pointer_;
};

/// \brief A precondition on the input data is violated (e.g. no particles, a grid over the memory budget).
/// \ingroup core
class InvalidInput : public Error {
 public:
  using Error::Error;
};

/// \brief The work was cancelled through the Context.
/// \ingroup core
class Cancelled : public Error {
 public:
  Cancelled() : Error("cancelled") {}
};

}  // namespace surfrec
