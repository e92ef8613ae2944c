// VTK XML serial files (.vtu UnstructuredGrid, .vtp PolyData), read from memory without VTK.
//
//   <VTKFile type="PolyData" byte_order="LittleEndian" header_type="UInt64" compressor="...">
//     <PolyData>
//       <Piece NumberOfPoints="..." NumberOfPolys="..."> <Points> <PointData> <Polys> ... </Piece>
//     </PolyData>
//     <AppendedData encoding="raw">_<binary blocks></AppendedData>
//   </VTKFile>
//
// Every binary block (inline base64 or appended) starts with a header of header_type words:
// uncompressed [byte count]; zlib-compressed [blocks][block size][last block size][compressed
// size of each block], then the zlib streams of the blocks one after the other. The XML part is
// read by a small tokenizer of our own (xml_parser.hpp); it stops at <AppendedData> and treats
// everything from "_" to the last "</AppendedData>" of the file as bytes. The blocks are read
// through BinaryStream (base64.hpp) and inflated by inflate_exact (inflate.hpp).
#include "vtk_xml_format.hpp"

#include <algorithm>
#include <array>
#include <bit>
#include <charconv>
#include <cstdint>
#include <cstring>
#include <functional>
#include <limits>
#include <memory>
#include <optional>
#include <span>
#include <string>
#include <string_view>
#include <type_traits>
#include <utility>
#include <vector>

#include "base64.hpp"
#include "inflate.hpp"
#include "surfrec/core/error.hpp"
#include "surfrec/io/file_util.hpp"
#include "xml_parser.hpp"

namespace surfrec::io::detail {
namespace {

namespace fs = std::filesystem;

// ---------------------------------------------------------------------------------------------
// Small helpers

std::string_view trim(std::string_view s) {
  while (!s.empty() && is_space(s.front())) s.remove_prefix(1);
  while (!s.empty() && is_space(s.back())) s.remove_suffix(1);
  return s;
}

std::optional<std::uint64_t> checked_mul(std::uint64_t a, std::uint64_t b) {
  if (a != 0 && b > std::numeric_limits<std::uint64_t>::max() / a) return std::nullopt;
  return a * b;
}

std::optional<std::uint64_t> checked_add(std::uint64_t a, std::uint64_t b) {
  if (b > std::numeric_limits<std::uint64_t>::max() - a) return std::nullopt;
  return a + b;
}

/// A non-negative decimal count with optional surrounding whitespace, or nullopt.
std::optional<std::uint64_t> parse_count(std::string_view text) {
  text = trim(text);
  if (!text.empty() && text.front() == '+') text.remove_prefix(1);
  std::uint64_t v = 0;
  const auto [ptr, ec] = std::from_chars(text.data(), text.data() + text.size(), v);
  if (text.empty() || ec != std::errc{} || ptr != text.data() + text.size()) return std::nullopt;
  return v;
}

// ---------------------------------------------------------------------------------------------
// Data arrays

enum class ValueType { Int8, UInt8, Int16, UInt16, Int32, UInt32, Int64, UInt64, Float32, Float64 };

constexpr std::pair<std::string_view, ValueType> kValueTypes[] = {
    {"Int8", ValueType::Int8},      {"UInt8", ValueType::UInt8},   {"Int16", ValueType::Int16},
    {"UInt16", ValueType::UInt16},  {"Int32", ValueType::Int32},   {"UInt32", ValueType::UInt32},
    {"Int64", ValueType::Int64},    {"UInt64", ValueType::UInt64}, {"Float32", ValueType::Float32},
    {"Float64", ValueType::Float64}};

std::size_t size_of(ValueType t) {
  switch (t) {
    case ValueType::Int8:
    case ValueType::UInt8:
      return 1;
    case ValueType::Int16:
    case ValueType::UInt16:
      return 2;
    case ValueType::Int32:
    case ValueType::UInt32:
    case ValueType::Float32:
      return 4;
    case ValueType::Int64:
    case ValueType::UInt64:
    case ValueType::Float64:
      return 8;
  }
  return 1;
}

bool is_floating(ValueType t) {
  return t == ValueType::Float32 || t == ValueType::Float64;
}

std::string_view type_name(ValueType t) {
  for (const auto& [name, type] : kValueTypes)
    if (type == t) return name;
  return "?";
}

enum class Encoding { ascii, binary, appended };

/// What a <DataArray> tag declares.
struct ArrayRef {
  const XmlElement* element = nullptr;
  std::string name;        ///< the Name attribute, empty if there is none
  bool is_string = false;  ///< String arrays are skipped, never decoded
  ValueType type = ValueType::Float32;
  std::uint64_t components = 1;
  Encoding encoding = Encoding::ascii;
  std::uint64_t offset = 0;  ///< appended: where its block starts in the appended data
};

/// "DataArray "velocity" (appended, offset 1200)" for messages.
std::string describe(const ArrayRef& a, const Errors& err) {
  std::string out = a.name.empty() ? std::string("an unnamed DataArray") : "DataArray " + in_quotes(a.name);
  switch (a.encoding) {
    case Encoding::ascii:
      return out + " (ascii, line " + std::to_string(err.line_of(a.element->offset)) + ")";
    case Encoding::binary:
      return out + " (binary, line " + std::to_string(err.line_of(a.element->offset)) + ")";
    case Encoding::appended:
      return out + " (appended, offset " + std::to_string(a.offset) + ")";
  }
  return out;
}

/// An array's description for messages, built only when a message needs it (it counts lines).
struct Described {
  const ArrayRef& array;
  const Errors& err;
};
std::string operator+(const Described& d, std::string_view s) {
  return describe(d.array, d.err) + std::string(s);
}
std::string operator+(const std::string& s, const Described& d) {
  return s + describe(d.array, d.err);
}

ArrayRef parse_array_ref(const XmlElement& e, const Errors& err) {
  ArrayRef a;
  a.element = &e;
  if (const std::string* name = e.attribute("Name")) a.name = *name;
  const std::string label = a.name.empty() ? std::string("a DataArray") : "DataArray " + in_quotes(a.name);
  const std::string* type = e.attribute("type");
  if (type == nullptr) err.at_line(e.offset, label + " has no type attribute");
  if (*type == "String") {
    a.is_string = true;
  } else {
    bool known = false;
    for (const auto& [n, t] : kValueTypes)
      if (*type == n) {
        a.type = t;
        known = true;
      }
    if (!known)
      err.at_line(e.offset, label + " has the type " + in_quotes(*type) +
                                ", not one of Int8, UInt8, Int16, UInt16, Int32, UInt32, Int64, UInt64, Float32, "
                                "Float64 or String");
  }
  if (const std::string* c = e.attribute("NumberOfComponents")) {
    const auto v = parse_count(*c);
    if (!v) err.at_line(e.offset, label + ": NumberOfComponents is " + in_quotes(*c) + ", not a count");
    a.components = std::max<std::uint64_t>(*v, 1);  // VTK reads 0 components as 1
  }
  const std::string* format = e.attribute("format");
  if (format == nullptr || *format == "ascii") {
    a.encoding = Encoding::ascii;  // VTK's default
  } else if (*format == "binary") {
    a.encoding = Encoding::binary;
  } else if (*format == "appended") {
    a.encoding = Encoding::appended;
    const std::string* offset = e.attribute("offset");
    if (offset == nullptr) err.at_line(e.offset, label + " is appended but has no offset attribute");
    const auto v = parse_count(*offset);
    if (!v) err.at_line(e.offset, label + ": offset is " + in_quotes(*offset) + ", not a number");
    a.offset = *v;
  } else {
    err.at_line(e.offset, label + " has the format " + in_quotes(*format) + ", not ascii, binary or appended");
  }
  return a;
}

/// `count` values of one array in binary form, in the file's byte order if `swap`.
struct DecodedArray {
  ValueType type = ValueType::Float32;
  std::size_t count = 0;
  bool swap = false;
  const std::uint8_t* bytes = nullptr;      ///< into `storage`, the caller's buffer or the file
  std::unique_ptr<std::uint8_t[]> storage;  ///< not zero-filled: every byte is written

  const std::uint8_t* data() const { return bytes; }
};

template <class T>
T load(const std::uint8_t* p, bool swap) {
  T v;
  if (!swap) {
    std::memcpy(&v, p, sizeof(T));
  } else {
    std::uint8_t b[sizeof(T)];
    for (std::size_t i = 0; i < sizeof(T); ++i) b[i] = p[sizeof(T) - 1 - i];
    std::memcpy(&v, b, sizeof(T));
  }
  return v;
}

template <class T, class Sink>
void for_each_typed(const DecodedArray& a, Sink& sink) {
  const std::uint8_t* p = a.data();
  if (a.swap) {
    for (std::size_t k = 0; k < a.count; ++k) sink(k, load<T>(p + k * sizeof(T), true));
  } else {
    for (std::size_t k = 0; k < a.count; ++k) sink(k, load<T>(p + k * sizeof(T), false));
  }
}

/// Calls `sink(k, value)` for every value, `value` of the array's own C++ type.
template <class Sink>
void for_each_value(const DecodedArray& a, Sink&& sink) {
  switch (a.type) {
    case ValueType::Int8:
      for_each_typed<std::int8_t>(a, sink);
      break;
    case ValueType::UInt8:
      for_each_typed<std::uint8_t>(a, sink);
      break;
    case ValueType::Int16:
      for_each_typed<std::int16_t>(a, sink);
      break;
    case ValueType::UInt16:
      for_each_typed<std::uint16_t>(a, sink);
      break;
    case ValueType::Int32:
      for_each_typed<std::int32_t>(a, sink);
      break;
    case ValueType::UInt32:
      for_each_typed<std::uint32_t>(a, sink);
      break;
    case ValueType::Int64:
      for_each_typed<std::int64_t>(a, sink);
      break;
    case ValueType::UInt64:
      for_each_typed<std::uint64_t>(a, sink);
      break;
    case ValueType::Float32:
      for_each_typed<float>(a, sink);
      break;
    case ValueType::Float64:
      for_each_typed<double>(a, sink);
      break;
  }
}

/// The file-wide settings from <VTKFile>.
struct FileSettings {
  std::string type;  ///< "UnstructuredGrid" or "PolyData"
  bool big_endian = false;
  std::size_t word = 4;  ///< bytes per header word (header_type)
  bool zlib = false;
};

/// Decodes DataArrays; knows the file's settings and where the appended data is.
class ArrayDecoder {
 public:
  ArrayDecoder(const XmlDocument& doc, const FileSettings& settings, const Errors& err)
      : doc_(doc), settings_(settings), err_(err) {}

  /// True if the values of `a` come out in the other byte order than this machine's.
  bool swapped(const ArrayRef& a) const {
    return a.encoding != Encoding::ascii && settings_.big_endian != (std::endian::native == std::endian::big);
  }

  /// The first `count` values of `a` (more may follow in the file and are ignored). They go into
  /// the memory `destination()` returns (count * size_of(a.type) bytes; called only once the file
  /// is known to hold them) or, without a destination, into memory of the result's own (raw
  /// appended data is then used in place).
  DecodedArray decode(const ArrayRef& a, std::uint64_t count,
                      const std::function<std::uint8_t*()>& destination = {}) const {
    const Described what{a, err_};
    const auto bytes = checked_mul(count, size_of(a.type));
    if (!bytes || *bytes > std::numeric_limits<std::size_t>::max() / 2)
      err_.plain(what + " would need " + std::to_string(count) + " values, more than any file holds");
    DecodedArray out;
    out.type = a.type;
    out.count = static_cast<std::size_t>(count);
    out.swap = swapped(a);
    Target target{out, destination, static_cast<std::size_t>(*bytes)};
    if (a.encoding == Encoding::ascii) {
      decode_ascii(a, what, target);
      return out;
    }
    std::string content_storage;
    if (a.encoding == Encoding::binary) {
      BinaryStream stream = BinaryStream::base64(content(a, content_storage));
      read_binary(stream, what, a.element->offset, true, target);
      return out;
    }
    const AppendedSection& appended = doc_.appended;
    if (!appended.present) err_.plain(what + " is appended, but the file has no <AppendedData> section");
    if (a.offset > appended.bytes.size())
      err_.plain(what + " starts beyond the end of the appended data (" + std::to_string(appended.bytes.size()) +
                 (appended.base64 ? " characters)" : " bytes)"));
    const std::string_view data = appended.bytes.substr(static_cast<std::size_t>(a.offset));
    BinaryStream stream = appended.base64 ? BinaryStream::base64(data) : BinaryStream::raw(data);
    read_binary(stream, what, appended.offset + static_cast<std::size_t>(a.offset), false, target);
    return out;
  }

 private:
  /// Where decoded bytes go: the caller's buffer, or memory allocated only once the file is known
  /// to hold that many bytes.
  struct Target {
    DecodedArray& out;
    const std::function<std::uint8_t*()>& destination;
    std::size_t size;
    std::uint8_t* into = nullptr;
    std::uint8_t* get() {
      if (into == nullptr) {
        if (destination) {
          into = destination();
        } else {
          out.storage = std::make_unique_for_overwrite<std::uint8_t[]>(size);
          into = out.storage.get();
        }
      }
      out.bytes = into;
      return into;
    }
  };

  /// The element's own text; pieces split by child elements are joined into `storage`.
  static std::string_view content(const ArrayRef& a, std::string& storage) {
    const auto& pieces = a.element->text;
    std::size_t non_blank = 0;
    std::string_view single;
    for (const std::string_view p : pieces)
      if (!all_space(p)) {
        ++non_blank;
        single = p;
      }
    if (non_blank <= 1) return single;
    for (const std::string_view p : pieces) storage.append(p.data(), p.size());
    return storage;
  }

  void decode_ascii(const ArrayRef& a, const Described& what, Target& target) const {
    const DecodedArray& out = target.out;
    std::string storage;
    const std::string_view text = content(a, storage);
    // Each value takes at least one character and one separator.
    if (out.count > text.size() / 2 + 1)
      err_.plain(what + " should hold " + std::to_string(out.count) + " values but its text has only " +
                 std::to_string(text.size()) + " characters");
    const std::size_t width = size_of(a.type);
    std::uint8_t* const dst = target.get();
    const char* p = text.data();
    const char* const end = text.data() + text.size();
    for (std::size_t k = 0; k < out.count; ++k) {
      while (p < end && is_space(*p)) ++p;
      if (p == end)
        err_.plain(what + " ends after " + std::to_string(k) + " of its " + std::to_string(out.count) + " values");
      const char* token_end = p;
      while (token_end < end && !is_space(*token_end)) ++token_end;
      const char* q = (*p == '+' && token_end - p > 1) ? p + 1 : p;
      if (!parse_ascii_value(a.type, q, token_end, dst + k * width))
        err_.plain("value " + std::to_string(k) + " of " + what + " is " +
                   in_quotes(std::string_view(p, static_cast<std::size_t>(token_end - p))) + ", not a " +
                   std::string(type_name(a.type)) + " number");
      p = token_end;
    }
  }

  template <class T>
  static bool parse_as(const char* p, const char* end, std::uint8_t* dst) {
    T v{};
    const auto [ptr, ec] = std::from_chars(p, end, v);
    if (ec != std::errc{} || ptr != end) return false;
    std::memcpy(dst, &v, sizeof(T));
    return true;
  }

  template <class T>
  static bool parse_integer(const char* p, const char* end, std::uint8_t* dst) {
    using Wide = std::conditional_t<std::is_signed_v<T>, std::int64_t, std::uint64_t>;
    Wide v{};
    const auto [ptr, ec] = std::from_chars(p, end, v);
    if (ec != std::errc{} || ptr != end || !std::in_range<T>(v)) return false;
    const T narrow = static_cast<T>(v);
    std::memcpy(dst, &narrow, sizeof(T));
    return true;
  }

  static bool parse_ascii_value(ValueType t, const char* p, const char* end, std::uint8_t* dst) {
    switch (t) {
      case ValueType::Int8:
        return parse_integer<std::int8_t>(p, end, dst);
      case ValueType::UInt8:
        return parse_integer<std::uint8_t>(p, end, dst);
      case ValueType::Int16:
        return parse_integer<std::int16_t>(p, end, dst);
      case ValueType::UInt16:
        return parse_integer<std::uint16_t>(p, end, dst);
      case ValueType::Int32:
        return parse_integer<std::int32_t>(p, end, dst);
      case ValueType::UInt32:
        return parse_integer<std::uint32_t>(p, end, dst);
      case ValueType::Int64:
        return parse_integer<std::int64_t>(p, end, dst);
      case ValueType::UInt64:
        return parse_integer<std::uint64_t>(p, end, dst);
      case ValueType::Float32:
        return parse_as<float>(p, end, dst);
      case ValueType::Float64:
        return parse_as<double>(p, end, dst);
    }
    return false;
  }

  /// Reads `n` bytes from `stream` into `out`, failing with a message about `what`.
  void read_into(BinaryStream& stream, std::uint8_t* out, std::size_t n, const Described& what, std::string_view part,
                 std::size_t start, bool inline_text) const {
    switch (stream.read(out, n)) {
      case BinaryStream::Status::ok:
        return;
      case BinaryStream::Status::ended:
        err_.plain(what + ": the data ends inside its " + std::string(part) + " (is the file truncated?)");
      case BinaryStream::Status::bad_character:
        if (inline_text)
          err_.at_line(start, what + " holds a character that is not base64 in its " + std::string(part));
        err_.at_byte(start + stream.position(),
                     what + " holds a character that is not base64 in its " + std::string(part));
    }
  }

  std::uint64_t read_word(BinaryStream& stream, const Described& what, std::size_t start, bool inline_text) const {
    std::uint8_t b[8] = {};
    read_into(stream, b, settings_.word, what, "header", start, inline_text);
    std::uint64_t v = 0;
    for (std::size_t i = 0; i < settings_.word; ++i) {
      const std::size_t k = settings_.big_endian ? i : settings_.word - 1 - i;
      v = (v << 8) | b[k];
    }
    return v;
  }

  /// [header][data] or [compression header][zlib blocks]; keeps the first `target.size` bytes.
  void read_binary(BinaryStream& stream, const Described& what, std::size_t start, bool inline_text,
                   Target& target) const {
    const std::string_view holder = inline_text ? "its text" : "the appended data";
    if (!settings_.zlib) {
      read_uncompressed(stream, what, start, inline_text, holder, target);
      return;
    }
    const BlockHeader header = read_block_header(stream, what, start, inline_text, holder, target);
    inflate_blocks(stream, header, what, start, inline_text, target);
  }

  /// The compression header of a zlib-compressed array.
  struct BlockHeader {
    std::uint64_t blocks = 0;               ///< number of blocks
    std::uint64_t block_size = 0;           ///< uncompressed size of every block but the last
    std::uint64_t last_size = 0;            ///< uncompressed size of the last block, 0 if it is a full one
    std::vector<std::uint64_t> compressed;  ///< compressed size of each block

    /// The uncompressed size of block `k`.
    std::uint64_t uncompressed(std::size_t k) const {
      return (k + 1 == compressed.size() && last_size != 0) ? last_size : block_size;
    }
  };

  /// One of the blocks that hold the first bytes of an array: compressed input, uncompressed
  /// size, bytes kept and where in the output they go.
  struct InflateJob {
    std::span<const std::uint8_t> input;
    std::size_t size = 0;
    std::size_t take = 0;
    std::size_t output = 0;
  };

  /// [byte count][data]: the count must fit in `holder` and cover `target.size` bytes.
  void read_uncompressed(BinaryStream& stream, const Described& what, std::size_t start, bool inline_text,
                         std::string_view holder, Target& target) const {
    DecodedArray& out = target.out;
    const std::size_t needed = target.size;
    const std::uint64_t declared = read_word(stream, what, start, inline_text);
    if (declared > stream.capacity())
      err_.plain(what + " claims " + std::to_string(declared) + " bytes but " + std::string(holder) + " holds " +
                 std::to_string(stream.capacity()));
    if (declared < needed)
      err_.plain(what + " holds " + std::to_string(declared) + " bytes, but " + std::to_string(out.count) + " " +
                 std::string(type_name(out.type)) + " values need " + std::to_string(needed));
    if (stream.is_raw() && !target.destination) {
      out.bytes = stream.view(needed).data();  // read in place
      return;
    }
    read_into(stream, target.get(), needed, what, "data", start, inline_text);
  }

  /// Reads and checks the compression header: the block sizes must fit in `holder`, cover
  /// `target.size` bytes once inflated and be within what zlib can inflate.
  BlockHeader read_block_header(BinaryStream& stream, const Described& what, std::size_t start, bool inline_text,
                                std::string_view holder, const Target& target) const {
    const DecodedArray& out = target.out;
    const std::size_t needed = target.size;
    BlockHeader h;
    h.blocks = read_word(stream, what, start, inline_text);
    h.block_size = read_word(stream, what, start, inline_text);
    h.last_size = read_word(stream, what, start, inline_text);
    if (h.blocks > stream.capacity() / settings_.word)
      err_.plain(what + " claims " + std::to_string(h.blocks) + " compressed blocks but " + std::string(holder) +
                 " holds only " + std::to_string(stream.capacity()) + " more bytes");
    if (h.blocks > 0 && h.last_size > h.block_size)
      err_.plain(what + " declares a last block of " + std::to_string(h.last_size) +
                 " bytes, larger than its block size " + std::to_string(h.block_size));
    std::uint64_t total = 0;
    if (h.blocks > 0) {
      const auto full = checked_mul(h.blocks - 1, h.block_size);
      const auto sum = full ? checked_add(*full, h.last_size == 0 ? h.block_size : h.last_size) : std::nullopt;
      if (!sum) err_.plain(what + " declares an impossible uncompressed size");
      total = *sum;
    }
    if (total < needed)
      err_.plain(what + " holds " + std::to_string(total) + " bytes once inflated, but " + std::to_string(out.count) +
                 " " + std::string(type_name(out.type)) + " values need " + std::to_string(needed));
    h.compressed.resize(static_cast<std::size_t>(h.blocks));
    std::uint64_t compressed_total = 0;
    for (std::size_t k = 0; k < h.compressed.size(); ++k) {
      const std::uint64_t c = h.compressed[k] = read_word(stream, what, start, inline_text);
      const auto sum = checked_add(compressed_total, c);
      if (!sum || *sum > stream.capacity())
        err_.plain(what + " claims compressed blocks of more bytes than " + std::string(holder) + " holds (" +
                   std::to_string(stream.capacity()) + ")");
      compressed_total = *sum;
      const std::uint64_t size = h.uncompressed(k);
      if (size > c * kMaxInflateRatio + kInflateSlack)
        err_.plain("the compressed block " + std::to_string(k + 1) + " of " + std::to_string(h.blocks) + " of " + what +
                   " claims to inflate " + std::to_string(c) + " bytes to " + std::to_string(size) +
                   ", more than zlib can");
    }
    return h;
  }

  /// Inflates the blocks that hold the first `target.size` bytes: raw blocks in parallel, base64
  /// ones one after the other as they are decoded.
  void inflate_blocks(BinaryStream& stream, const BlockHeader& h, const Described& what, std::size_t start,
                      bool inline_text, Target& target) const {
    const std::size_t needed = target.size;
    std::uint8_t* const into = target.get();
    auto block_name = [&](std::size_t k) {
      return "the compressed block " + std::to_string(k + 1) + " of " + std::to_string(h.blocks) + " of " + what;
    };
    std::vector<InflateJob> jobs;
    for (std::size_t k = 0, done = 0; k < h.compressed.size() && done < needed; ++k) {
      InflateJob job;
      job.size = static_cast<std::size_t>(h.uncompressed(k));
      job.take = std::min(job.size, needed - done);
      job.output = done;
      if (stream.is_raw()) job.input = stream.view(static_cast<std::size_t>(h.compressed[k]));
      jobs.push_back(job);
      done += job.take;
    }
    if (stream.is_raw()) {
      // Raw blocks are independent: inflate them in parallel, report the first failure.
      std::vector<std::string> problems(jobs.size());
      const auto n = static_cast<std::int64_t>(jobs.size());
#pragma omp parallel for schedule(dynamic, 4) if (n > 16)
      for (std::int64_t k = 0; k < n; ++k) {
        try {
          problems[static_cast<std::size_t>(k)] = inflate_job(jobs[static_cast<std::size_t>(k)], into);
        } catch (const std::exception&) {
          problems[static_cast<std::size_t>(k)] = "cannot be inflated: not enough memory";
        }
      }
      for (std::size_t k = 0; k < problems.size(); ++k)
        if (!problems[k].empty()) err_.plain(block_name(k) + " " + problems[k]);
      return;
    }
    std::vector<std::uint8_t> packed;  // one block's compressed bytes, decoded from base64
    for (std::size_t k = 0; k < jobs.size(); ++k) {
      packed.resize(static_cast<std::size_t>(h.compressed[k]));
      read_into(stream, packed.data(), packed.size(), what, "compressed data", start, inline_text);
      jobs[k].input = packed;
      const std::string problem = inflate_job(jobs[k], into);
      if (!problem.empty()) err_.plain(block_name(k) + " " + problem);
    }
  }

  /// Inflates one block into `into + job.output`, keeping `job.take` of its `job.size` bytes.
  static std::string inflate_job(const InflateJob& job, std::uint8_t* into) {
    if (job.take == job.size) return inflate_exact(job.input, into + job.output, job.size);
    std::vector<std::uint8_t> whole(job.size);
    std::string problem = inflate_exact(job.input, whole.data(), whole.size());
    if (problem.empty()) std::memcpy(into + job.output, whole.data(), job.take);
    return problem;
  }

  const XmlDocument& doc_;
  const FileSettings& settings_;
  const Errors& err_;
};

// ---------------------------------------------------------------------------------------------
// Values to surfrec types

static_assert(sizeof(Vec3f) == 3 * sizeof(float), "Vec3f arrays are filled as packed floats");

/// Converts `values` (three per point) into `out`.
void to_vec3(const DecodedArray& values, Vec3f* out) {
  for_each_value(values, [out](std::size_t k, auto v) {
    Vec3f& p = out[k / 3];
    const float f = static_cast<float>(v);
    switch (k % 3) {
      case 0:
        p.x = f;
        break;
      case 1:
        p.y = f;
        break;
      default:
        p.z = f;
        break;
    }
  });
}

void to_floats(const DecodedArray& values, float* out) {
  for_each_value(values, [out](std::size_t k, auto v) { out[k] = static_cast<float>(v); });
}

/// Integer `values` into `out`; a value outside int32 is an error naming the array and the point.
void to_ints(const DecodedArray& values, std::int32_t* out, const std::string& name, int components,
             std::size_t first_point, const Errors& err) {
  for_each_value(values, [&](std::size_t k, auto v) {
    using T = decltype(v);
    if constexpr (std::is_integral_v<T>) {
      if constexpr (sizeof(T) >= 4) {
        if (!std::in_range<std::int32_t>(v)) {
          const std::size_t point = first_point + k / static_cast<std::size_t>(components);
          err.plain("point array " + in_quotes(name) + " holds " + std::to_string(v) + " at point " +
                    std::to_string(point) + ", which does not fit a 32-bit signed integer");
        }
      }
      out[k] = static_cast<std::int32_t>(v);
    }
  });
}

/// Integral value `v` as int64, or nullopt (too large, fractional, NaN).
template <class T>
std::optional<std::int64_t> as_int64(T v) {
  if constexpr (std::is_integral_v<T>) {
    if (!std::in_range<std::int64_t>(v)) return std::nullopt;
    return static_cast<std::int64_t>(v);
  } else {
    if (!(v >= -9.0e18 && v <= 9.0e18) || static_cast<T>(static_cast<std::int64_t>(v)) != v) return std::nullopt;
    return static_cast<std::int64_t>(v);
  }
}

/// A fixed-size array whose elements start uninitialised (each one is written before it is read).
template <class T>
struct Buffer {
  std::unique_ptr<T[]> values;
  std::size_t size = 0;
  explicit Buffer(std::size_t n = 0) : values(n > 0 ? std::make_unique_for_overwrite<T[]>(n) : nullptr), size(n) {}
  T& operator[](std::size_t k) { return values[k]; }
  const T& operator[](std::size_t k) const { return values[k]; }
  const T* data() const { return values.get(); }
  const T* begin() const { return values.get(); }
  const T* end() const { return values.get() + size; }
};

/// Cell offsets or types as 64-bit integers.
Buffer<std::int64_t> to_indices(const DecodedArray& values, const std::string& what, const Errors& err) {
  Buffer<std::int64_t> out(values.count);
  for_each_value(values, [&](std::size_t k, auto v) {
    const auto i = as_int64(v);
    if (!i) err.plain(what + " holds " + std::to_string(v) + " at position " + std::to_string(k) + ", not an index");
    out[k] = *i;
  });
  return out;
}

/// A piece's connectivity as indices into all points of the file (piece-local index + `base`),
/// each checked against `points`; `offsets` and `first_cell` only name the cell in messages.
Buffer<std::uint32_t> to_point_ids(const DecodedArray& values, std::int64_t base, std::uint64_t points,
                                   const Buffer<std::int64_t>& offsets, std::size_t first_cell, const Errors& err) {
  Buffer<std::uint32_t> out(values.count);
  const auto limit = static_cast<std::int64_t>(points) - base;
  for_each_value(values, [&](std::size_t k, auto v) {
    const auto i = as_int64(v);
    if (!i || *i < -base || *i >= limit) {
      const auto cell = static_cast<std::size_t>(
          std::upper_bound(offsets.begin(), offsets.end(), static_cast<std::int64_t>(k)) - offsets.begin());
      err.plain(
          "cell " + std::to_string(first_cell + cell) + " refers to point " +
          (i && *i < std::numeric_limits<std::int64_t>::max() - base ? std::to_string(*i + base) : std::to_string(v)) +
          " but there are only " + std::to_string(points) + " points");
    }
    out[k] = static_cast<std::uint32_t>(*i + base);
  });
  return out;
}

// ---------------------------------------------------------------------------------------------
// The dataset

/// One point array as the first piece declares it.
struct PointArray {
  std::string label;             ///< its name, or "unnamed_<index>"
  bool convert = false;          ///< numeric with 1-4 components: becomes an Attribute (or the normals)
  std::vector<ArrayRef> pieces;  ///< its DataArray in every piece
};

/// A piece's cell block (<Cells>, <Polys>, <Strips>).
struct CellBlock {
  Buffer<std::int64_t> offsets;  ///< end of each cell in `ids`
  Buffer<std::uint32_t> ids;     ///< indices into all points of the file, checked
  Buffer<std::int64_t> types;    ///< .vtu only
};

struct Piece {
  const XmlElement* element = nullptr;
  std::size_t index = 0;
  std::uint64_t points = 0;
  std::size_t first_point = 0;  ///< index of its first point in the whole file
  std::optional<ArrayRef> coordinates;
};

class XmlVtkReader {
 public:
  XmlVtkReader(std::span<const std::uint8_t> bytes, const fs::path& path)
      : text_(reinterpret_cast<const char*>(bytes.data()), bytes.size()),
        err_(text_, path),
        doc_(parse_xml(text_, err_)),
        decoder_(doc_, settings_, err_) {
    read_settings();
    read_pieces();
  }

  ParticleSet particles() {
    if (total_points_ == 0) err_.plain("contains no points");
    ParticleSet out;
    out.positions = positions();
    for (const PointArray& a : arrays_)
      if (a.convert) out.attributes.push_back(attribute(a));
    return out;
  }

  TriangleMesh mesh() {
    TriangleMesh mesh;
    mesh.vertices = positions();
    read_cells(mesh.triangles, mesh.quads);
    const PointArray* normals = normals_array();
    if (normals != nullptr) {
      for (const Piece& piece : pieces_) read_vec3(normals->pieces[piece.index], piece, mesh.normals);
    }
    for (const PointArray& a : arrays_)
      if (a.convert && &a != normals) mesh.attributes.push_back(attribute(a));
    return mesh;
  }

 private:
  void read_settings() {
    const XmlElement& root = doc_.elements[0];
    if (root.name != "VTKFile")
      err_.at_line(root.offset,
                   "not a VTK XML file: the top element is <" + std::string(root.name) + ">, not <VTKFile>");
    const std::string* type = root.attribute("type");
    if (type == nullptr) err_.at_line(root.offset, "the <VTKFile> element has no type attribute");
    if (*type != "UnstructuredGrid" && *type != "PolyData")
      err_.at_line(root.offset, "VTK XML type " + in_quotes(*type) +
                                    " is not supported (surfrec reads UnstructuredGrid .vtu and PolyData .vtp files)");
    settings_.type = *type;
    if (const std::string* order = root.attribute("byte_order")) {
      if (*order == "BigEndian")
        settings_.big_endian = true;
      else if (*order != "LittleEndian")
        err_.at_line(root.offset, "byte_order " + in_quotes(*order) + " is neither LittleEndian nor BigEndian");
    }
    if (const std::string* header = root.attribute("header_type")) {
      if (*header == "UInt64")
        settings_.word = 8;
      else if (*header != "UInt32")
        err_.at_line(root.offset, "header_type " + in_quotes(*header) + " is neither UInt32 nor UInt64");
    }
    if (const std::string* compressor = root.attribute("compressor"); compressor != nullptr && !compressor->empty()) {
      if (*compressor != "vtkZLibDataCompressor")
        err_.at_line(root.offset, "unsupported compressor " + in_quotes(*compressor) +
                                      " (surfrec reads uncompressed and vtkZLibDataCompressor files)");
      settings_.zlib = true;
    }
    dataset_ = doc_.first_child(root, settings_.type);
    if (dataset_ == nullptr)
      err_.at_line(root.offset, "the <VTKFile> element holds no <" + settings_.type + "> element");
  }

  std::uint64_t count_attribute(const Piece& piece, const char* key, bool required) const {
    const std::string* text = piece.element->attribute(key);
    if (text == nullptr) {
      if (required) err_.at_line(piece.element->offset, piece_name(piece) + " has no " + key + " attribute");
      return 0;
    }
    const auto v = parse_count(*text);
    if (!v)
      err_.at_line(piece.element->offset,
                   piece_name(piece) + ": " + key + " is " + in_quotes(*text) + ", not a number");
    return *v;
  }

  static std::string piece_name(const Piece& piece) { return "Piece " + std::to_string(piece.index); }

  /// The DataArray children of `parent`.
  std::vector<ArrayRef> arrays_of(const XmlElement* parent) const {
    std::vector<ArrayRef> out;
    if (parent == nullptr) return out;
    for (const XmlElement* e : doc_.children(*parent, "DataArray")) out.push_back(parse_array_ref(*e, err_));
    return out;
  }

  void read_pieces() {
    const std::vector<const XmlElement*> elements = doc_.children(*dataset_, "Piece");
    if (elements.empty()) err_.at_line(dataset_->offset, "the <" + settings_.type + "> element holds no <Piece>");
    const bool grid = settings_.type == "UnstructuredGrid";
    for (const XmlElement* element : elements) {
      Piece piece;
      piece.element = element;
      piece.index = pieces_.size();
      piece.points = count_attribute(piece, "NumberOfPoints", true);
      if (grid) {
        const std::uint64_t cells = count_attribute(piece, "NumberOfCells", true);
        if (doc_.first_child(*element, "Cells") == nullptr)  // as VTK, even without cells
          err_.at_line(element->offset,
                       piece_name(piece) + " declares " + std::to_string(cells) + " cells but has no <Cells> element");
      }
      const auto total = checked_add(total_points_, piece.points);
      if (!total || *total > std::numeric_limits<std::size_t>::max() / 64)
        err_.at_line(element->offset, piece_name(piece) + " claims " + std::to_string(piece.points) +
                                          " points, more than any file holds");
      piece.first_point = static_cast<std::size_t>(total_points_);
      total_points_ = *total;
      if (piece.points > 0) {
        const XmlElement* points = doc_.first_child(*element, "Points");
        const std::vector<ArrayRef> coordinates = arrays_of(points);
        if (coordinates.empty())
          err_.at_line(element->offset, piece_name(piece) + " declares " + std::to_string(piece.points) +
                                            " points but has no <Points> element with a DataArray");
        if (coordinates[0].is_string || coordinates[0].components != 3)
          err_.at_line(coordinates[0].element->offset,
                       piece_name(piece) + ": the point coordinates must be a numeric DataArray with 3 components");
        piece.coordinates = coordinates[0];
      }
      read_point_arrays(piece);
      pieces_.push_back(piece);
    }
  }

  /// Registers the point arrays of the first piece; checks later pieces carry the same ones.
  void read_point_arrays(const Piece& piece) {
    const XmlElement* data = doc_.first_child(*piece.element, "PointData");
    std::vector<ArrayRef> refs = arrays_of(data);
    // VTK keeps the first of several arrays with the same name and drops the others.
    std::vector<ArrayRef> kept;
    for (ArrayRef& r : refs) {
      const bool duplicate =
          !r.name.empty() && std::any_of(kept.begin(), kept.end(), [&](const ArrayRef& k) { return k.name == r.name; });
      if (!duplicate) kept.push_back(std::move(r));
    }
    if (piece.index == 0) {
      if (data != nullptr) {
        if (const std::string* n = data->attribute("Normals")) active_normals_ = *n;
      }
      for (std::size_t i = 0; i < kept.size(); ++i) {
        PointArray a;
        a.label = kept[i].name.empty() ? "unnamed_" + std::to_string(i) : kept[i].name;
        a.convert = !kept[i].is_string && kept[i].components <= 4;
        a.pieces.push_back(kept[i]);
        arrays_.push_back(std::move(a));
      }
      return;
    }
    if (kept.size() != arrays_.size())
      err_.at_line(piece.element->offset, piece_name(piece) + " has " + std::to_string(kept.size()) +
                                              " point arrays but Piece 0 has " + std::to_string(arrays_.size()) +
                                              " (every piece must carry the same arrays)");
    for (std::size_t i = 0; i < kept.size(); ++i) {
      const ArrayRef& first = arrays_[i].pieces[0];
      if (kept[i].name != first.name || kept[i].is_string != first.is_string || kept[i].type != first.type ||
          kept[i].components != first.components)
        err_.at_line(kept[i].element->offset, piece_name(piece) + ": point array " + std::to_string(i) + " (" +
                                                  in_quotes(kept[i].name) +
                                                  ") differs in name, type or components from " + "that of Piece 0 (" +
                                                  in_quotes(first.name) + ")");
      arrays_[i].pieces.push_back(kept[i]);
    }
  }

  /// Reads the 3-component array `a` of `piece` into `out` (all points of the file).
  void read_vec3(const ArrayRef& a, const Piece& piece, std::vector<Vec3f>& out) const {
    if (piece.points == 0) return;
    if (a.type == ValueType::Float32 && !decoder_.swapped(a)) {
      decoder_.decode(a, piece.points * 3, [&] {
        out.resize(piece.first_point + static_cast<std::size_t>(piece.points));
        return reinterpret_cast<std::uint8_t*>(out.data() + piece.first_point);
      });
      return;
    }
    const DecodedArray values = decoder_.decode(a, piece.points * 3);
    out.resize(piece.first_point + static_cast<std::size_t>(piece.points));
    to_vec3(values, out.data() + piece.first_point);
  }

  std::vector<Vec3f> positions() const {
    std::vector<Vec3f> out;
    for (const Piece& piece : pieces_) read_vec3(*piece.coordinates, piece, out);
    return out;
  }

  Attribute attribute(const PointArray& a) const {
    Attribute out;
    out.name = a.label;
    const ArrayRef& first = a.pieces[0];
    out.type = is_floating(first.type) ? ScalarType::Float32 : ScalarType::Int32;
    out.components = static_cast<int>(first.components);
    for (const Piece& piece : pieces_) {
      if (piece.points == 0) continue;
      const ArrayRef& ref = a.pieces[piece.index];
      const std::uint64_t count = piece.points * first.components;
      const std::size_t base = piece.first_point * static_cast<std::size_t>(first.components);
      const bool native = !decoder_.swapped(ref);
      const auto n = static_cast<std::size_t>(count);
      if (out.type == ScalarType::Float32) {
        auto place = [&] {
          out.floats.resize(base + n);
          return out.floats.data() + base;
        };
        if (ref.type == ValueType::Float32 && native) {
          decoder_.decode(ref, count, [&] { return reinterpret_cast<std::uint8_t*>(place()); });
        } else {
          const DecodedArray values = decoder_.decode(ref, count);
          to_floats(values, place());
        }
      } else {
        auto place = [&] {
          out.ints.resize(base + n);
          return out.ints.data() + base;
        };
        if (ref.type == ValueType::Int32 && native) {
          decoder_.decode(ref, count, [&] { return reinterpret_cast<std::uint8_t*>(place()); });
        } else {
          const DecodedArray values = decoder_.decode(ref, count);
          to_ints(values, place(), out.name, out.components, piece.first_point, err_);
        }
      }
    }
    return out;
  }

  /// The PointData's active Normals, else an array named "Normals"; only if 3 floating components.
  const PointArray* normals_array() const {
    const PointArray* chosen = nullptr;
    if (!active_normals_.empty()) {
      for (const PointArray& a : arrays_)
        if (a.pieces[0].name == active_normals_ && !a.pieces[0].is_string) chosen = &a;
      if (chosen != nullptr && chosen->pieces[0].components != 3)
        err_.at_line(chosen->pieces[0].element->offset,
                     "the PointData names " + in_quotes(active_normals_) + " as its Normals, but that array has " +
                         std::to_string(chosen->pieces[0].components) + " components, not 3");
    }
    if (chosen == nullptr) {
      for (const PointArray& a : arrays_)
        if (a.pieces[0].name == "Normals" && !a.pieces[0].is_string) chosen = &a;
    }
    if (chosen == nullptr || chosen->pieces[0].components != 3 || !is_floating(chosen->pieces[0].type)) return nullptr;
    return chosen;
  }

  /// Offsets, point indices (and types) of the block `name` of a piece; empty if it has no cells.
  /// `first_cell` is the number of cells of this kind in the pieces before (for messages).
  CellBlock cell_block(const Piece& piece, const char* name, std::uint64_t cells, bool with_types,
                       std::size_t first_cell) const {
    CellBlock block;
    if (cells == 0) return block;
    const std::string where = piece_name(piece) + " <" + name + ">";
    const XmlElement* element = doc_.first_child(*piece.element, name);
    if (element == nullptr)
      err_.at_line(piece.element->offset, piece_name(piece) + " declares " + std::to_string(cells) + " cells in <" +
                                              name + "> but has no such element");
    const std::vector<ArrayRef> refs = arrays_of(element);
    auto find = [&](const char* array) -> const ArrayRef& {
      for (const ArrayRef& r : refs)
        if (r.name == array && !r.is_string) return r;
      err_.at_line(element->offset, where + " has no numeric DataArray named \"" + array + "\"");
    };
    const ArrayRef& offsets = find("offsets");
    block.offsets = to_indices(decoder_.decode(offsets, cells), where + " offsets", err_);
    std::int64_t previous = 0;
    for (std::size_t c = 0; c < block.offsets.size; ++c) {
      if (block.offsets[c] < previous)
        err_.at_line(offsets.element->offset, where + ": offset " + std::to_string(block.offsets[c]) + " of cell " +
                                                  std::to_string(c) + " is smaller than the one before (" +
                                                  std::to_string(previous) + ")");
      previous = block.offsets[c];
    }
    const DecodedArray connectivity = decoder_.decode(find("connectivity"), static_cast<std::uint64_t>(previous));
    block.ids = to_point_ids(connectivity, static_cast<std::int64_t>(piece.first_point), total_points_, block.offsets,
                             first_cell, err_);
    if (with_types) block.types = to_indices(decoder_.decode(find("types"), cells), where + " types", err_);
    return block;
  }

  /// Calls `f(cell, ids, n)` for every cell of `block`.
  template <class F>
  static void for_each_cell(const CellBlock& block, F&& f) {
    std::int64_t start = 0;
    for (std::size_t c = 0; c < block.offsets.size; ++c) {
      const std::int64_t end = block.offsets[c];
      f(c, block.ids.data() + start, static_cast<std::size_t>(end - start));
      start = end;
    }
  }

  /// A polygon: 4 points become a quad in `quads`, others are fanned into `out`.
  static void fan(std::vector<std::array<std::uint32_t, 3>>& out, std::vector<std::array<std::uint32_t, 4>>& quads,
                  const std::uint32_t* ids, std::size_t n) {
    if (n == 4) {
      quads.push_back({ids[0], ids[1], ids[2], ids[3]});
      return;
    }
    for (std::size_t j = 1; j + 1 < n; ++j) out.push_back({ids[0], ids[j], ids[j + 1]});
  }

  static void strip(std::vector<std::array<std::uint32_t, 3>>& out, const std::uint32_t* ids, std::size_t n) {
    for (std::size_t j = 0; j + 2 < n; ++j) {
      if (j % 2 == 0)
        out.push_back({ids[j], ids[j + 1], ids[j + 2]});
      else
        out.push_back({ids[j + 1], ids[j], ids[j + 2]});
    }
  }

  /// Triangles of the cells of `block` whose type `wanted` accepts (all cells if it has no types).
  static std::size_t triangle_count(const CellBlock& block) {
    std::size_t count = 0;
    for_each_cell(block, [&](std::size_t, const std::uint32_t*, std::size_t n) { count += n > 2 ? n - 2 : 0; });
    return count;
  }

  /// The triangles and quads of all cell blocks.
  void read_cells(std::vector<std::array<std::uint32_t, 3>>& out, std::vector<std::array<std::uint32_t, 4>>& quads) const {
    if (total_points_ > std::numeric_limits<std::uint32_t>::max())
      err_.plain("has more points than a mesh can index with 32 bits");
    if (settings_.type == "PolyData") {
      // VTK gathers the polygons of all pieces, then their strips.
      std::vector<CellBlock> polys, strips;
      std::size_t poly_cells = 0, strip_cells = 0, count = 0;
      for (const Piece& piece : pieces_) {
        polys.push_back(cell_block(piece, "Polys", count_attribute(piece, "NumberOfPolys", false), false, poly_cells));
        strips.push_back(
            cell_block(piece, "Strips", count_attribute(piece, "NumberOfStrips", false), false, strip_cells));
        poly_cells += polys.back().offsets.size;
        strip_cells += strips.back().offsets.size;
        count += triangle_count(polys.back()) + triangle_count(strips.back());
      }
      out.reserve(count);
      for (const CellBlock& b : polys)
        for_each_cell(b, [&](std::size_t, const std::uint32_t* ids, std::size_t n) { fan(out, quads, ids, n); });
      for (const CellBlock& b : strips)
        for_each_cell(b, [&](std::size_t, const std::uint32_t* ids, std::size_t n) { strip(out, ids, n); });
      return;
    }
    std::size_t volume_cells = 0, cells_before = 0;
    for (const Piece& piece : pieces_) {
      const CellBlock cells =
          cell_block(piece, "Cells", count_attribute(piece, "NumberOfCells", true), true, cells_before);
      cells_before += cells.offsets.size;
      for_each_cell(cells, [&](std::size_t c, const std::uint32_t* ids, std::size_t n) {
        switch (cells.types[c]) {
          case 5:  // triangle
          case 7:  // polygon
          case 9:  // quad
            fan(out, quads, ids, n);
            break;
          case 6:
            strip(out, ids, n);
            break;  // triangle strip
          case 0:   // empty cell
          case 1:   // vertex
          case 2:   // poly-vertex
          case 3:   // line
          case 4:   // poly-line
            break;
          default:
            ++volume_cells;
        }
      });
    }
    if (volume_cells > 0)
      err_.plain("holds " + std::to_string(volume_cells) +
                 " cells that are neither surface polygons, lines nor vertices; only surface meshes are supported");
  }

  std::string_view text_;
  Errors err_;
  XmlDocument doc_;
  FileSettings settings_;
  ArrayDecoder decoder_;
  const XmlElement* dataset_ = nullptr;
  std::vector<Piece> pieces_;
  std::vector<PointArray> arrays_;
  std::string active_normals_;
  std::uint64_t total_points_ = 0;
};

/// The `type` attribute of the <VTKFile> start tag in the first bytes of a file, if visible.
std::string sniffed_type(std::string_view head) {
  if (head.starts_with("\xEF\xBB\xBF")) head.remove_prefix(3);
  while (!head.empty() && is_space(head.front())) head.remove_prefix(1);
  if (!head.starts_with("<?xml") && !head.starts_with("<VTKFile") && !head.starts_with("<!--")) return {};
  const std::size_t start = head.find("<VTKFile");
  if (start == std::string_view::npos) return {};
  std::string_view tag = head.substr(start + 8);
  tag = tag.substr(0, tag.find('>'));
  std::size_t pos = 0;
  while ((pos = tag.find("type", pos)) != std::string_view::npos) {
    const bool word_start = pos > 0 && is_space(tag[pos - 1]);
    std::size_t i = pos + 4;
    pos = i;
    if (!word_start) continue;
    while (i < tag.size() && is_space(tag[i])) ++i;
    if (i >= tag.size() || tag[i] != '=') continue;
    ++i;
    while (i < tag.size() && is_space(tag[i])) ++i;
    if (i >= tag.size() || (tag[i] != '"' && tag[i] != '\'')) continue;
    const std::size_t end = tag.find(tag[i], i + 1);
    if (end == std::string_view::npos) return {};
    return std::string(tag.substr(i + 1, end - i - 1));
  }
  return {};
}

class VtkXmlParticleFormat final : public ParticleFormat {
 public:
  std::string name() const override { return "vtk_xml"; }
  std::vector<std::string> extensions() const override { return {".vtu", ".vtp"}; }
  bool sniff(std::string_view head) const override {
    const std::string type = sniffed_type(head);
    return type == "UnstructuredGrid" || type == "PolyData";
  }
  ParticleSet read(const fs::path& path) const override { return parse(read_file_bytes(path), path); }
  bool can_parse_memory() const override { return true; }
  ParticleSet parse(std::span<const std::uint8_t> bytes, const fs::path& path) const override {
    return XmlVtkReader(bytes, path).particles();
  }
};

class VtpMeshReader final : public MeshFormat {
 public:
  std::string name() const override { return "vtp_reader"; }
  std::vector<std::string> extensions() const override { return {".vtp"}; }
  bool can_read() const override { return true; }
  bool can_write() const override { return false; }
  TriangleMesh read(const fs::path& path) const override { return parse(read_file_bytes(path), path); }
  bool can_parse_memory() const override { return true; }
  TriangleMesh parse(std::span<const std::uint8_t> bytes, const fs::path& path) const override {
    return XmlVtkReader(bytes, path).mesh();
  }
  void write(const TriangleMesh&, const fs::path& path, const MeshWriteOptions&) const override {
    throw IoError(path, "the vtp_reader format only reads; .vtp files are written by the vtp format");
  }
};

}  // namespace

std::unique_ptr<ParticleFormat> make_vtk_xml_particle_format() {
  return std::make_unique<VtkXmlParticleFormat>();
}

std::unique_ptr<MeshFormat> make_vtp_mesh_reader() {
  return std::make_unique<VtpMeshReader>();
}

}  // namespace surfrec::io::detail
