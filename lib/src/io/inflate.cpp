// inflate_exact (inflate.hpp): one zlib stream into a buffer of its declared size.
#include "inflate.hpp"

#include <zlib.h>

#include <limits>

namespace surfrec::io::detail {

std::string inflate_exact(std::span<const std::uint8_t> in, std::uint8_t* out, std::size_t size) {
  if (in.size() > std::numeric_limits<uInt>::max() || size > std::numeric_limits<uInt>::max())
    return "is larger than 4 GiB, which surfrec does not read";
  z_stream zs{};
  if (inflateInit(&zs) != Z_OK) return "cannot be inflated (zlib failed to start)";
  struct End {
    z_stream* s;
    ~End() { inflateEnd(s); }
  } end{&zs};
  std::uint8_t dummy = 0;
  zs.next_in = const_cast<Bytef*>(in.data());
  zs.avail_in = static_cast<uInt>(in.size());
  zs.next_out = size > 0 ? out : &dummy;
  zs.avail_out = static_cast<uInt>(size);
  const int rc = inflate(&zs, Z_FINISH);
  if (rc == Z_STREAM_END) {
    if (zs.total_out != size)
      return "inflates to " + std::to_string(zs.total_out) + " bytes, not the " + std::to_string(size) +
             " its header declares";
    return {};
  }
  if (rc == Z_DATA_ERROR || rc == Z_NEED_DICT || rc == Z_STREAM_ERROR)
    return std::string("does not inflate (zlib: ") + (zs.msg != nullptr ? zs.msg : "corrupt data") + ")";
  if (rc == Z_MEM_ERROR) return "cannot be inflated: not enough memory";
  if (zs.avail_out == 0) return "inflates to more than the " + std::to_string(size) + " bytes its header declares";
  return "is cut short (its zlib stream ends early)";
}

}  // namespace surfrec::io::detail
