// BinaryStream (base64.hpp): raw bytes, or base64 decoded through a 256-entry table.
#include "base64.hpp"

#include <cstring>

namespace surfrec::io::detail {
namespace {

constexpr signed char kB64Space = -2;
constexpr signed char kB64Pad = -3;
constexpr signed char kB64Bad = -1;

struct Base64Table {
  signed char value[256];
  constexpr Base64Table() : value{} {
    for (int c = 0; c < 256; ++c) value[c] = kB64Bad;
    for (int c = 0; c < 26; ++c) {
      value['A' + c] = static_cast<signed char>(c);
      value['a' + c] = static_cast<signed char>(26 + c);
    }
    for (int c = 0; c < 10; ++c) value['0' + c] = static_cast<signed char>(52 + c);
    value[static_cast<unsigned char>('+')] = 62;
    value[static_cast<unsigned char>('/')] = 63;
    value[static_cast<unsigned char>('=')] = kB64Pad;
    for (const char c : {' ', '\t', '\n', '\r'}) value[static_cast<unsigned char>(c)] = kB64Space;
  }
};
constexpr Base64Table kBase64;

}  // namespace

BinaryStream::Status BinaryStream::read(std::uint8_t* out, std::size_t n) {
  if (!base64_) {
    if (data_.size() - pos_ < n) return Status::ended;
    if (n > 0) std::memcpy(out, data_.data() + pos_, n);
    pos_ += n;
    return Status::ok;
  }
  std::size_t written = 0;
  const std::size_t size = data_.size();
  while (written < n) {
    if (pos_ >= size) return Status::ended;
    const signed char v = kBase64.value[static_cast<unsigned char>(data_[pos_])];
    if (v >= 0) {
      bits_ = (bits_ << 6) | static_cast<std::uint32_t>(v);
      held_ += 6;
      if (held_ >= 8) {
        held_ -= 8;
        out[written++] = static_cast<std::uint8_t>((bits_ >> held_) & 0xFFu);
      }
    } else if (v == kB64Pad) {
      bits_ = 0;
      held_ = 0;
    } else if (v == kB64Bad) {
      return Status::bad_character;
    }
    ++pos_;
  }
  return Status::ok;
}

std::span<const std::uint8_t> BinaryStream::view(std::size_t n) {
  if (data_.size() - pos_ < n) return {};
  const auto* p = reinterpret_cast<const std::uint8_t*>(data_.data()) + pos_;
  pos_ += n;
  return {p, n};
}

}  // namespace surfrec::io::detail
