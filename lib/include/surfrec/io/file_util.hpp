#pragma once
/// \file
/// \brief Helpers shared by the format implementations: whole-file reads, gzip, atomic writes,
/// bounds-checked big/little-endian decoding.

#include <cstdint>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <functional>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include "surfrec/core/error.hpp"

namespace surfrec::io {

/// \brief Reads a whole file into memory.
/// \throw IoError if it is missing, a directory or unreadable.
std::vector<std::uint8_t> read_file_bytes(const std::filesystem::path& path);

/// \brief A file read front to back in pieces, for readers that keep only part of it in memory.
class SequentialFile {
 public:
  /// \brief Opens `path` with the checks of read_file_bytes().
  /// \throw IoError if it is missing, a directory or unreadable.
  explicit SequentialFile(const std::filesystem::path& path);
  /// \brief The file's size when it was opened.
  std::uint64_t size() const { return size_; }
  /// \brief Bytes read so far.
  std::uint64_t offset() const { return offset_; }
  /// \brief Reads the next `n` bytes into `out`.
  /// \throw IoError if the file ends before them (it shrank after it was opened) or the read fails.
  void read(char* out, std::size_t n);
  /// \brief Moves past the next `n` bytes without reading them (they must lie within size()).
  void skip(std::uint64_t n);

 private:
  std::filesystem::path path_;
  std::ifstream in_;
  std::uint64_t size_ = 0;
  std::uint64_t offset_ = 0;
};

/// \brief The first `max_bytes` bytes of a file (fewer if it is shorter).
std::string read_file_head(const std::filesystem::path& path, std::size_t max_bytes);

/// \brief True if the data starts with the gzip magic bytes.
bool is_gzip(std::string_view head);

/// \brief Decompresses a gzip stream; output is capped at `max_output` bytes.
/// \throw IoError (naming `path`) if the stream is corrupt, truncated or exceeds the cap.
std::vector<std::uint8_t> gunzip(std::span<const std::uint8_t> compressed, const std::filesystem::path& path,
                                 std::uint64_t max_output);

/// \brief Writes `data` gzip-compressed into `path` (not atomically; see write_atomically()).
/// \throw IoError if the file cannot be written.
void write_gzip_file(const std::filesystem::path& path, const std::vector<std::uint8_t>& data);

/// \brief Writes a file through `write_to(temp_path)` then renames it over `path`.
/// The temporary lives in the same folder; it is removed if `write_to` throws.
/// \throw IoError naming `path`.
void write_atomically(const std::filesystem::path& path,
                      const std::function<void(const std::filesystem::path& temp_path)>& write_to);

/// \brief Bounds-checked cursor over bytes; every read names the file and offset on failure.
class ByteReader {
 public:
  ByteReader(const std::uint8_t* data, std::size_t size, std::filesystem::path path)
      : data_(data), size_(size), path_(std::move(path)) {}

  std::size_t offset() const { return pos_; }
  std::size_t remaining() const { return size_ - pos_; }
  const std::filesystem::path& path() const { return path_; }
  /// \brief Throws an IoError "<what>: needs N bytes, file ends after M" unless `n` bytes remain.
  void require(std::size_t n, std::string_view what) const;
  const std::uint8_t* take(std::size_t n, std::string_view what) {
    require(n, what);
    const std::uint8_t* p = data_ + pos_;
    pos_ += n;
    return p;
  }
  std::uint8_t u8(std::string_view what) { return *take(1, what); }
  std::uint16_t be_u16(std::string_view what);
  std::uint32_t be_u32(std::string_view what);
  std::int32_t be_i32(std::string_view what) { return static_cast<std::int32_t>(be_u32(what)); }
  float be_f32(std::string_view what);
  /// \brief An error at the current offset.
  [[noreturn]] void fail(const std::string& problem) const { throw IoError(path_, problem, pos_); }

 private:
  const std::uint8_t* data_;
  std::size_t size_;
  std::size_t pos_ = 0;
  std::filesystem::path path_;
};

inline std::uint32_t load_be_u32(const std::uint8_t* p) {
  return (std::uint32_t{p[0]} << 24) | (std::uint32_t{p[1]} << 16) | (std::uint32_t{p[2]} << 8) | std::uint32_t{p[3]};
}
inline float load_be_f32(const std::uint8_t* p) {
  const std::uint32_t u = load_be_u32(p);
  float f;
  std::memcpy(&f, &u, 4);
  return f;
}
inline std::uint32_t load_le_u32(const std::uint8_t* p) {
  return std::uint32_t{p[0]} | (std::uint32_t{p[1]} << 8) | (std::uint32_t{p[2]} << 16) | (std::uint32_t{p[3]} << 24);
}
inline float load_le_f32(const std::uint8_t* p) {
  const std::uint32_t u = load_le_u32(p);
  float f;
  std::memcpy(&f, &u, 4);
  return f;
}

/// \brief Lower-cased extension including compound ones such as ".bgeo.gz".
std::string lower_extension(const std::filesystem::path& path);

/// \brief A path as UTF-8 text for messages (works with wide paths on Windows).
std::string display(const std::filesystem::path& path);

}  // namespace surfrec::io
