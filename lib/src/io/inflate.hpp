#pragma once
/// \file
/// \brief zlib inflation of the compressed blocks of VTK XML files, and the bounds the VTK XML
/// reader (vtk_xml_format.cpp) checks block headers against. Private to the library; the only
/// part of that reader that sees zlib.

#include <cstddef>
#include <cstdint>
#include <span>
#include <string>

namespace surfrec::io::detail {

/// \brief Deflate compresses at most 1032:1, so a block of `c` compressed bytes that claims to
/// inflate to more than `c * kMaxInflateRatio + kInflateSlack` bytes is refused before inflating.
constexpr std::uint64_t kMaxInflateRatio = 1032;
/// \brief The bytes allowed beyond `c * kMaxInflateRatio` for a block of `c` compressed bytes.
constexpr std::uint64_t kInflateSlack = 1024;

/// \brief Inflates one zlib stream `in` into exactly `size` bytes at `out`.
/// \return the problem, to follow the name of the block in a message ("does not inflate (zlib:
/// ...)", "inflates to 10 bytes, not the 12 its header declares", ...), or empty on success.
std::string inflate_exact(std::span<const std::uint8_t> in, std::uint8_t* out, std::size_t size);

}  // namespace surfrec::io::detail
