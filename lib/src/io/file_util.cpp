#include "surfrec/io/file_util.hpp"

#include <zlib.h>

#include <algorithm>
#include <atomic>
#include <cerrno>
#include <chrono>
#include <fstream>
#include <random>
#include <system_error>

namespace surfrec::io {

namespace fs = std::filesystem;

std::string display(const fs::path& path) {
  const auto u8 = path.u8string();
  return std::string(u8.begin(), u8.end());
}

std::string lower_extension(const fs::path& path) {
  std::string name = display(path.filename());
  std::transform(name.begin(), name.end(), name.begin(),
                 [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
  const auto last = name.rfind('.');
  if (last == std::string::npos || last == 0) return "";
  if (name.compare(last, std::string::npos, ".gz") == 0) {
    const auto prev = name.rfind('.', last - 1);
    if (prev != std::string::npos && prev != 0) return name.substr(prev);
  }
  return name.substr(last);
}

namespace {
void check_regular_file(const fs::path& path) {
  std::error_code ec;
  const auto status = fs::status(path, ec);
  if (ec || !fs::exists(status)) throw IoError(path, "file does not exist");
  if (fs::is_directory(status)) throw IoError(path, "is a directory, expected a file");
  if (!fs::is_regular_file(status)) throw IoError(path, "is not a regular file");
}
}  // namespace

std::vector<std::uint8_t> read_file_bytes(const fs::path& path) {
  check_regular_file(path);
  std::ifstream in(path, std::ios::binary);
  if (!in) throw IoError(path, "cannot be opened for reading");
  in.seekg(0, std::ios::end);
  const std::streamoff size = in.tellg();
  if (size < 0) throw IoError(path, "cannot determine the file size");
  in.seekg(0, std::ios::beg);
  std::vector<std::uint8_t> data(static_cast<std::size_t>(size));
  if (size > 0 && !in.read(reinterpret_cast<char*>(data.data()), size))
    throw IoError(path, "read failed after " + std::to_string(in.gcount()) + " bytes");
  return data;
}

SequentialFile::SequentialFile(const fs::path& path) : path_(path) {
  check_regular_file(path);
  in_.open(path, std::ios::binary);
  if (!in_) throw IoError(path, "cannot be opened for reading");
  in_.seekg(0, std::ios::end);
  const std::streamoff size = in_.tellg();
  if (size < 0) throw IoError(path, "cannot determine the file size");
  in_.seekg(0, std::ios::beg);
  size_ = static_cast<std::uint64_t>(size);
}

void SequentialFile::read(char* out, std::size_t n) {
  if (n == 0) return;
  if (!in_.read(out, static_cast<std::streamsize>(n)))
    throw IoError(path_, "read failed after " + std::to_string(offset_ + static_cast<std::uint64_t>(in_.gcount())) +
                             " of " + std::to_string(size_) + " bytes (was the file changed while it was read?)");
  offset_ += n;
}

void SequentialFile::skip(std::uint64_t n) {
  if (n == 0) return;
  if (n > size_ - offset_ || !in_.seekg(static_cast<std::streamoff>(n), std::ios::cur))
    throw IoError(path_, "cannot move past byte " + std::to_string(offset_ + n) + " of " + std::to_string(size_));
  offset_ += n;
}

std::string read_file_head(const fs::path& path, std::size_t max_bytes) {
  check_regular_file(path);
  std::ifstream in(path, std::ios::binary);
  if (!in) throw IoError(path, "cannot be opened for reading");
  std::string head(max_bytes, '\0');
  in.read(head.data(), static_cast<std::streamsize>(max_bytes));
  head.resize(static_cast<std::size_t>(in.gcount()));
  return head;
}

bool is_gzip(std::string_view head) {
  return head.size() >= 2 && static_cast<unsigned char>(head[0]) == 0x1f && static_cast<unsigned char>(head[1]) == 0x8b;
}

std::vector<std::uint8_t> gunzip(std::span<const std::uint8_t> compressed, const fs::path& path,
                                 std::uint64_t max_output) {
  z_stream zs{};
  if (inflateInit2(&zs, 15 + 32) != Z_OK) throw IoError(path, "cannot initialise gzip decompression");
  // One byte beyond the bound tells "exactly at the bound" from "over it".
  const std::uint64_t capacity = max_output + 1;
  // A gzip member ends with its size modulo 2³²: the output's likely size (a guess only, for a
  // stream of several members or one over 4 GiB, which the loop below grows past). Fresh pages are
  // expensive, so a guess of four times the input is only for streams without that trailer.
  std::uint64_t guess = std::max<std::uint64_t>(compressed.size() * 4ull, 1u << 16);
  // The trailer is only trusted where it is plausible: a truncated file ends in arbitrary bytes,
  // and a stream of several members ends with the last one's size (0 for an empty end member).
  if (compressed.size() >= 18 && compressed[0] == 0x1f && compressed[1] == 0x8b) {
    const std::size_t end = compressed.size();
    const std::uint64_t trailer = std::uint64_t{compressed[end - 4]} | std::uint64_t{compressed[end - 3]} << 8 |
                                  std::uint64_t{compressed[end - 2]} << 16 | std::uint64_t{compressed[end - 1]} << 24;
    if (trailer >= compressed.size() / 2 && trailer <= 64ull * compressed.size()) guess = trailer;
  }
  std::vector<std::uint8_t> out;
  out.resize(static_cast<std::size_t>(std::min<std::uint64_t>(capacity, guess)));
  zs.next_in = const_cast<Bytef*>(compressed.data());
  std::size_t in_left = compressed.size();
  std::size_t produced = 0;
  int rc = Z_OK;
  while (true) {
    if (produced > max_output || (produced == out.size() && out.size() >= capacity)) {
      inflateEnd(&zs);
      throw IoError(path, "decompressed data exceeds the limit of " + std::to_string(max_output) + " bytes");
    }
    if (produced == out.size()) out.resize(static_cast<std::size_t>(std::min<std::uint64_t>(capacity, out.size() * 2)));
    const auto in_chunk = static_cast<uInt>(std::min<std::size_t>(in_left, 1u << 30));
    const auto out_chunk = static_cast<uInt>(std::min<std::size_t>(out.size() - produced, 1u << 30));
    zs.avail_in = in_chunk;
    zs.next_out = out.data() + produced;
    zs.avail_out = out_chunk;
    rc = inflate(&zs, Z_NO_FLUSH);
    in_left -= in_chunk - zs.avail_in;
    produced += out_chunk - zs.avail_out;
    if (rc == Z_STREAM_END) break;
    if (rc == Z_BUF_ERROR && in_left == 0 && zs.avail_in == 0) {
      inflateEnd(&zs);
      throw IoError(path, "gzip stream is truncated (ends after " + std::to_string(compressed.size()) +
                              " compressed bytes, " + std::to_string(produced) + " decompressed)");
    }
    if (rc != Z_OK && rc != Z_BUF_ERROR) {
      const std::string reason = zs.msg ? zs.msg : "unknown error";
      const std::uint64_t at = compressed.size() - in_left;
      inflateEnd(&zs);
      throw IoError(path, "gzip stream is corrupt: " + reason, at);
    }
  }
  inflateEnd(&zs);
  if (produced > max_output)
    throw IoError(path, "decompressed data exceeds the limit of " + std::to_string(max_output) + " bytes");
  out.resize(produced);
  return out;
}

void write_gzip_file(const fs::path& path, const std::vector<std::uint8_t>& data) {
  z_stream zs{};
  if (deflateInit2(&zs, 6, Z_DEFLATED, 15 + 16, 8, Z_DEFAULT_STRATEGY) != Z_OK)
    throw IoError(path, "cannot initialise gzip compression");
  std::vector<std::uint8_t> out(deflateBound(&zs, static_cast<uLong>(data.size())) + 64);
  zs.next_in = const_cast<Bytef*>(data.data());
  zs.avail_in = static_cast<uInt>(data.size());
  zs.next_out = out.data();
  zs.avail_out = static_cast<uInt>(out.size());
  const int rc = deflate(&zs, Z_FINISH);
  out.resize(zs.total_out);
  deflateEnd(&zs);
  if (rc != Z_STREAM_END) throw IoError(path, "gzip compression failed");
  std::ofstream file(path, std::ios::binary);
  file.write(reinterpret_cast<const char*>(out.data()), static_cast<std::streamsize>(out.size()));
  file.flush();
  if (!file) throw IoError(path, "write failed (disk full?)");
}

void write_atomically(const fs::path& path, const std::function<void(const fs::path& temp_path)>& write_to) {
  static std::atomic<std::uint64_t> counter{0};
  const fs::path folder = path.has_parent_path() ? path.parent_path() : fs::path(".");
  std::error_code ec;
  if (!fs::is_directory(folder, ec)) throw IoError(path, "output folder does not exist");
  const auto stamp = static_cast<std::uint64_t>(std::chrono::steady_clock::now().time_since_epoch().count());
  const fs::path temp = folder / (path.filename().u8string() + u8".tmp-" +
                                  fs::path(std::to_string(stamp ^ (counter++ * 0x9E3779B97F4A7C15ull))).u8string());
  {
    // Creating the file first tells a read-only or locked folder apart from a failed write.
    errno = 0;
    std::ofstream probe(temp, std::ios::binary);
    if (!probe) {
      const int err = errno;
      throw IoError(path, "cannot create a file in the output folder " + display(folder) + ": " +
                              (err ? std::generic_category().message(err) : std::string("not writable")));
    }
  }
  try {
    write_to(temp);
  } catch (const IoError&) {
    // A full disk is the usual reason for a failed write: say so, with the numbers.
    const fs::space_info space = fs::space(folder, ec);
    const bool full = !ec && space.available < (1u << 20);
    fs::remove(temp, ec);
    if (full)
      throw IoError(path, "the disk is full (" + std::to_string(space.available) + " bytes free in " + display(folder) +
                              "); nothing was written");
    throw;
  } catch (...) {
    fs::remove(temp, ec);
    throw;
  }
  fs::rename(temp, path, ec);
  if (ec) {
    std::error_code ignored;
    fs::remove(temp, ignored);
    throw IoError(path, "cannot rename the temporary file into place: " + ec.message());
  }
}

void ByteReader::require(std::size_t n, std::string_view what) const {
  if (n > size_ - pos_)
    throw IoError(path_,
                  "file ends early: " + std::string(what) + " needs " + std::to_string(n) + " bytes, only " +
                      std::to_string(size_ - pos_) + " left",
                  pos_);
}

std::uint16_t ByteReader::be_u16(std::string_view what) {
  const std::uint8_t* p = take(2, what);
  return static_cast<std::uint16_t>((p[0] << 8) | p[1]);
}
std::uint32_t ByteReader::be_u32(std::string_view what) {
  return load_be_u32(take(4, what));
}
float ByteReader::be_f32(std::string_view what) {
  return load_be_f32(take(4, what));
}

}  // namespace surfrec::io
