#pragma once
/// \file
/// \brief Sequential reading of the bytes of one VTK XML DataArray block, raw or base64-encoded,
/// for the VTK XML reader (vtk_xml_format.cpp). Private to the library.

#include <cstddef>
#include <cstdint>
#include <span>
#include <string_view>

namespace surfrec::io::detail {

/// \brief Sequential reader of the bytes of one array: raw bytes, or base64 text decoded as it is
/// read.
///
/// Whitespace in base64 text is skipped. '=' ends a group of four characters, so separately
/// encoded header and data (VTK writes the compression header that way) decode the same as one
/// stream.
class BinaryStream {
 public:
  /// \brief What read() found.
  enum class Status {
    ok,            ///< all bytes were read
    ended,         ///< the data ended first
    bad_character  ///< base64 text holds a character that is neither base64 nor whitespace
  };

  /// \brief A stream over `bytes`, taken as they are.
  static BinaryStream raw(std::string_view bytes) { return BinaryStream(bytes, false); }
  /// \brief A stream over the bytes that the base64 `text` encodes.
  static BinaryStream base64(std::string_view text) { return BinaryStream(text, true); }

  /// \brief True for a stream of raw bytes (which view() can hand out in place).
  bool is_raw() const { return !base64_; }
  /// \brief An upper bound of the bytes still to come.
  std::uint64_t capacity() const {
    const std::uint64_t left = data_.size() - pos_;
    return base64_ ? left / 4 * 3 + 3 : left;
  }
  /// \brief Characters (or bytes) consumed so far.
  std::size_t position() const { return pos_; }

  /// \brief Copies the next `n` bytes into `out`.
  Status read(std::uint8_t* out, std::size_t n);
  /// \brief Raw streams only: the next `n` bytes without copying, or empty if fewer remain.
  std::span<const std::uint8_t> view(std::size_t n);

 private:
  BinaryStream(std::string_view data, bool base64) : data_(data), base64_(base64) {}
  std::string_view data_;
  bool base64_;
  std::size_t pos_ = 0;
  std::uint32_t bits_ = 0;
  int held_ = 0;
};

}  // namespace surfrec::io::detail
