// Legacy VTK reader (.vtk): POLYDATA and UNSTRUCTURED_GRID, ASCII and big-endian BINARY, both cell
// layouts. Parses from memory, or from a file read in pieces: only a window of it is held, from the
// start of the values being decoded on, and arrays that are not kept are skipped unread in binary
// files, so a reader that keeps only the positions needs little more than them. Every count in the
// file is checked against the bytes that follow before a vector is sized from it, multiplications
// are overflow-checked, and every read is bounded by the data, so arbitrary bytes give an IoError,
// never a crash or a huge allocation.
//
// The grammar follows the file format documentation; where it is silent, the behaviour was taken
// from what VTK 9.1's readers do with test files (keywords and types are case-insensitive, names
// decode %XX escapes, a later array replaces an earlier one of the same name, ASCII NaN/Inf are
// rejected, ASCII COLOR_SCALARS are floats scaled to bytes).
#include "vtk_legacy_format.hpp"

#include <algorithm>
#include <array>
#include <cctype>
#include <charconv>
#include <cstdint>
#include <cstring>
#include <limits>
#include <memory>
#include <optional>
#include <span>
#include <string>
#include <string_view>
#include <type_traits>
#include <unordered_map>
#include <utility>
#include <vector>

#include "../core/parallel.hpp"
#include "formats.hpp"
#include "surfrec/io/file_util.hpp"

namespace surfrec::io::detail {
namespace {

namespace fs = std::filesystem;

constexpr std::string_view kMagic = "# vtk DataFile";

// ---------------------------------------------------------------------------------------------
// Small text helpers

bool is_space(char c) {
  return c == ' ' || c == '\n' || c == '\t' || c == '\r' || c == '\v' || c == '\f';
}

char to_lower(char c) {
  return c >= 'A' && c <= 'Z' ? static_cast<char>(c - 'A' + 'a') : c;
}

/// Case-insensitive comparison with a lower-case keyword.
bool is_keyword(std::string_view word, std::string_view lower_keyword) {
  if (word.size() != lower_keyword.size()) return false;
  for (std::size_t i = 0; i < word.size(); ++i)
    if (to_lower(word[i]) != lower_keyword[i]) return false;
  return true;
}

std::string lower(std::string_view s) {
  std::string out(s);
  for (char& c : out) c = to_lower(c);
  return out;
}

std::string_view trim(std::string_view s) {
  while (!s.empty() && is_space(s.front())) s.remove_prefix(1);
  while (!s.empty() && is_space(s.back())) s.remove_suffix(1);
  return s;
}

/// A token from the file for a message: quoted, at most 40 characters, non-printable bytes as '?'.
std::string shown(std::string_view s) {
  std::string out = "\"";
  for (std::size_t i = 0; i < s.size() && i < 40; ++i) {
    const auto c = static_cast<unsigned char>(s[i]);
    out.push_back(c >= 0x20 && c < 0x7f ? static_cast<char>(c) : '?');
  }
  if (s.size() > 40) out += "...";
  return out + "\"";
}

int hex_value(char c) {
  if (c >= '0' && c <= '9') return c - '0';
  if (c >= 'a' && c <= 'f') return c - 'a' + 10;
  if (c >= 'A' && c <= 'F') return c - 'A' + 10;
  return -1;
}

/// Array names in legacy files escape spaces and other characters as %XX (hex), e.g. "my%20name".
std::string decode_name(std::string_view word) {
  std::string out;
  out.reserve(word.size());
  for (std::size_t i = 0; i < word.size(); ++i) {
    if (word[i] == '%' && i + 2 < word.size() && hex_value(word[i + 1]) >= 0 && hex_value(word[i + 2]) >= 0) {
      out.push_back(static_cast<char>(hex_value(word[i + 1]) * 16 + hex_value(word[i + 2])));
      i += 2;
    } else {
      out.push_back(word[i]);
    }
  }
  return out;
}

/// a * b, or nullopt if it does not fit 64 bits.
std::optional<std::uint64_t> multiply(std::uint64_t a, std::uint64_t b) {
  if (a != 0 && b > std::numeric_limits<std::uint64_t>::max() / a) return std::nullopt;
  return a * b;
}

/// True if the decimal number `t` (already known not to fit a floating type) is tiny rather than
/// huge, i.e. its magnitude is below 1. Used to tell underflow (read as zero) from overflow.
bool is_tiny_number(std::string_view t) {
  if (!t.empty() && (t.front() == '-' || t.front() == '+')) t.remove_prefix(1);
  std::int64_t magnitude = 0;  // decimal exponent of the first non-zero digit
  bool seen_digit = false, seen_point = false;
  std::int64_t digits_before_point = 0, zeros_after_point = 0;
  std::size_t i = 0;
  for (; i < t.size(); ++i) {
    const char c = t[i];
    if (c == '.') {
      seen_point = true;
    } else if (c >= '0' && c <= '9') {
      if (!seen_digit && c == '0') {
        if (seen_point) ++zeros_after_point;
        continue;
      }
      if (!seen_digit) seen_digit = true;
      if (!seen_point) ++digits_before_point;
    } else {
      break;
    }
  }
  if (!seen_digit) return true;  // all zeros
  magnitude = digits_before_point > 0 ? digits_before_point - 1 : -(zeros_after_point + 1);
  if (i < t.size() && (t[i] == 'e' || t[i] == 'E')) {
    ++i;
    bool negative = false;
    if (i < t.size() && (t[i] == '-' || t[i] == '+')) negative = t[i++] == '-';
    std::int64_t exponent = 0;
    for (; i < t.size() && t[i] >= '0' && t[i] <= '9'; ++i)
      exponent = std::min<std::int64_t>(exponent * 10 + (t[i] - '0'), 1'000'000'000);
    magnitude += negative ? -exponent : exponent;
  }
  return magnitude < 0;
}

// ---------------------------------------------------------------------------------------------
// Data types

enum class Code { U8, I8, I16, U16, I32, U32, I64, U64, F32, F64, String };

/// A legacy data type name and how its values are stored.
struct DataType {
  std::string_view name;  ///< lower case, as in the file
  Code code;
  int bytes;  ///< bytes of one binary value (0 for strings)
  bool is_integer() const { return code != Code::F32 && code != Code::F64 && code != Code::String; }
  bool is_floating() const { return code == Code::F32 || code == Code::F64; }
};

/// Every type this reader accepts. "long" is 64 bits in files written on Linux and macOS;
/// "vtkidtype" is written as 32-bit integers in binary files (and read as 64-bit in ASCII).
constexpr std::array<DataType, 18> kTypes = {{{"unsigned_char", Code::U8, 1},
                                              {"char", Code::I8, 1},
                                              {"signed_char", Code::I8, 1},
                                              {"short", Code::I16, 2},
                                              {"unsigned_short", Code::U16, 2},
                                              {"int", Code::I32, 4},
                                              {"unsigned_int", Code::U32, 4},
                                              {"vtktypeint32", Code::I32, 4},
                                              {"vtktypeuint32", Code::U32, 4},
                                              {"long", Code::I64, 8},
                                              {"unsigned_long", Code::U64, 8},
                                              {"vtktypeint64", Code::I64, 8},
                                              {"vtktypeuint64", Code::U64, 8},
                                              {"vtkidtype", Code::I32, 4},
                                              {"float", Code::F32, 4},
                                              {"double", Code::F64, 8},
                                              {"string", Code::String, 0},
                                              {"utf8_string", Code::String, 0}}};

constexpr DataType kUnsignedChar = kTypes[0];
constexpr DataType kInt32 = kTypes[5];
constexpr DataType kFloat = kTypes[14];

/// Range of values an ASCII integer of `type` may hold.
std::pair<std::int64_t, std::uint64_t> ascii_range(const DataType& type) {
  switch (type.code) {
    case Code::U8:
      return {0, 255};
    case Code::I8:
      return {-128, 127};
    case Code::I16:
      return {-32768, 32767};
    case Code::U16:
      return {0, 65535};
    case Code::I32:
      if (type.name == "vtkidtype")
        return {std::numeric_limits<std::int64_t>::min(), std::numeric_limits<std::int64_t>::max()};
      return {std::numeric_limits<std::int32_t>::min(), std::numeric_limits<std::int32_t>::max()};
    case Code::U32:
      return {0, std::numeric_limits<std::uint32_t>::max()};
    case Code::I64:
      return {std::numeric_limits<std::int64_t>::min(), std::numeric_limits<std::int64_t>::max()};
    default:
      return {0, std::numeric_limits<std::uint64_t>::max()};
  }
}

/// An unsigned 64-bit value above the int64 range.
struct Huge {
  std::uint64_t value;
};

template <class V>
std::string value_text(V v) {
  if constexpr (std::is_same_v<V, Huge>) {
    return std::to_string(v.value);
  } else if constexpr (std::is_same_v<V, double>) {
    char buffer[64];
    const auto result = std::to_chars(buffer, buffer + sizeof buffer, v);
    return std::string(buffer, result.ptr);
  } else {
    return std::to_string(v);
  }
}

// ---------------------------------------------------------------------------------------------
// What a file holds

/// One point array, in the order VTK's point data would hold it.
struct PointArray {
  std::string name;
  bool numeric = false;  ///< false: a string array (never an attribute or normals)
  bool usable = false;   ///< numeric with 1–4 components: becomes an Attribute
  bool floating = false;
  int components = 0;
  std::uint64_t tuples = 0;
  Attribute attribute;      ///< the values, if usable
  std::string range_error;  ///< set if an integer value does not fit Int32 (reported if the array is used)
};

/// Cells of one block as offsets into a connectivity list (kept only where a mesh needs them).
struct CellList {
  bool present = false;
  std::vector<std::int64_t> offsets{0};
  std::vector<std::int64_t> ids;
  std::uint64_t count() const { return offsets.size() - 1; }
};

struct LegacyContent {
  bool unstructured = false;
  bool has_points = false;
  std::vector<Vec3f> points;
  std::vector<PointArray> arrays;
  std::optional<std::size_t> active_normals;  ///< index in `arrays` of the first NORMALS section
  CellList polygons, strips, cells;           ///< POLYDATA polygons and strips; UNSTRUCTURED_GRID cells
  bool has_cell_types = false;
  std::vector<std::int32_t> cell_types;
};

enum class CellBlockKind { Vertices, Lines, Polygons, Strips, Cells };

// ---------------------------------------------------------------------------------------------
// The parser

class Parser {
 public:
  /// Parses bytes in memory. `attributes` false: point data arrays are checked but not kept.
  Parser(std::span<const std::uint8_t> bytes, const fs::path& path, bool for_mesh, bool attributes = true)
      : window_(reinterpret_cast<const char*>(bytes.data())),
        end_(bytes.size()),
        size_(bytes.size()),
        path_(path),
        for_mesh_(for_mesh),
        attributes_(attributes) {}
  /// Parses a file read front to back in pieces.
  Parser(SequentialFile& file, const fs::path& path, bool for_mesh, bool attributes = true)
      : window_(nullptr),
        end_(0),
        size_(static_cast<std::size_t>(file.size())),
        file_(&file),
        path_(path),
        for_mesh_(for_mesh),
        attributes_(attributes) {}

  LegacyContent parse() {
    parse_header();
    parse_body();
    return std::move(content_);
  }

 private:
  enum class Section { Geometry, PointData, CellData };

  // --- positions and messages ---------------------------------------------------------------

  /// An error at the last token read: its line in ASCII files, its byte offset in binary ones.
  [[noreturn]] void fail(const std::string& problem) const {
    if (binary_) throw IoError(path_, problem, token_pos_);
    throw IoError::at_line(path_, problem, token_line_);
  }
  /// An error at a byte offset (binary data).
  [[noreturn]] void fail_at_byte(const std::string& problem, std::size_t offset) const {
    throw IoError(path_, problem, offset);
  }
  std::size_t remaining() const { return size_ - pos_; }

  // --- the window -------------------------------------------------------------------------------
  // Offsets are the file's. The window holds bytes [base_, end_); reading past end_ loads more,
  // drops what lies before keep_from_ and moves the rest to the buffer's start. So a view into the
  // window (word(), rest_of_line()) is valid until the next read: the parser uses or copies each
  // one before it reads on. keep_from_ only moves forward at mark_consumed(), where nothing before
  // pos_ is needed again (next_word_is() goes back to a position after it).

  /// True if byte p exists, loading it if needed.
  bool available(std::size_t p) { return p < end_ || load_through(p); }
  char at(std::size_t p) const { return window_[p - base_]; }
  const char* pointer(std::size_t p) const { return window_ + (p - base_); }
  /// Bytes before pos_ are no longer needed.
  void mark_consumed() { keep_from_ = pos_; }

  /// Loads the file up to byte p and at least kChunk bytes further (fewer at its end); false if p
  /// lies past the end of the data.
  bool load_through(std::size_t p) {
    if (file_ == nullptr || p >= size_) return false;
    if (keep_from_ > end_) {  // bytes skipped unread
      file_->skip(keep_from_ - end_);
      base_ = end_ = keep_from_;
    }
    const std::size_t kept = end_ - keep_from_;
    const std::size_t more = std::min(size_ - end_, std::max(kChunk, p + 1 - end_));
    if (kept + more > capacity_) {  // a long line or token: grow geometrically
      const std::size_t capacity = std::max(kept + more, 2 * capacity_);
      std::unique_ptr<char[]> bigger(new char[capacity]);
      if (kept > 0) std::memcpy(bigger.get(), pointer(keep_from_), kept);
      buffer_ = std::move(bigger);
      capacity_ = capacity;
    } else if (kept > 0 && keep_from_ > base_) {
      std::memmove(buffer_.get(), pointer(keep_from_), kept);
    }
    file_->read(buffer_.get() + kept, more);
    window_ = buffer_.get();
    base_ = keep_from_;
    end_ += more;
    return p < end_;
  }

  // --- text -----------------------------------------------------------------------------------

  void skip_space() {
    while (available(pos_)) {
      const char c = at(pos_);
      if (c == '\n') {
        ++line_;
      } else if (!is_space(c)) {
        break;
      }
      ++pos_;
    }
  }

  /// The next whitespace-separated word, empty at the end of the file.
  std::string_view word() {
    skip_space();
    token_pos_ = pos_;
    token_line_ = line_;
    const std::size_t start = pos_;
    while (available(pos_) && !is_space(at(pos_))) ++pos_;
    if (pos_ == start) return {};  // at the end (possibly past the window, after skipped bytes)
    return {pointer(start), pos_ - start};
  }

  /// True if the next word is `lower_keyword` (case-insensitive); consumes nothing.
  bool next_word_is(std::string_view lower_keyword) {
    const std::size_t pos = pos_;
    const std::uint64_t line = line_;
    const std::size_t token_pos = token_pos_;
    const std::uint64_t token_line = token_line_;
    const bool match = is_keyword(word(), lower_keyword);
    pos_ = pos;
    line_ = line;
    token_pos_ = token_pos;
    token_line_ = token_line;
    return match;
  }

  /// The rest of the current line without its newline (consumed); nullopt at the end of the file.
  std::optional<std::string_view> rest_of_line() {
    if (!available(pos_)) return std::nullopt;
    const std::size_t start = pos_;
    std::size_t end = size_;
    for (std::size_t scan = pos_; scan < end_ || load_through(scan); scan = end_) {
      const void* newline = std::memchr(pointer(scan), '\n', end_ - scan);
      if (newline) {
        end = scan + static_cast<std::size_t>(static_cast<const char*>(newline) - pointer(scan));
        break;
      }
    }
    pos_ = end < size_ ? end + 1 : size_;
    if (end < size_) ++line_;
    std::string_view line(pointer(start), end - start);
    if (!line.empty() && line.back() == '\r') line.remove_suffix(1);
    return line;
  }

  /// A word that must be there; `what` names it for the message.
  std::string_view required_word(const std::string& what) {
    const std::string_view w = word();
    if (w.empty()) fail("the file ends where " + what + " was expected (the file is truncated)");
    return w;
  }

  /// A non-negative decimal count.
  std::uint64_t count_word(const std::string& what) {
    const std::string_view w = required_word(what);
    std::uint64_t value = 0;
    const auto [ptr, ec] = std::from_chars(w.data(), w.data() + w.size(), value);
    if (ec != std::errc{} || ptr != w.data() + w.size())
      fail("expected " + what + " (a non-negative integer), found " + shown(w));
    return value;
  }

  const DataType& type_word(const std::string& what, bool allow_strings) {
    const std::string_view w = required_word("the data type of " + what);
    const std::string name = lower(w.substr(0, 32));
    if (w.size() <= 32) {
      for (const DataType& t : kTypes) {
        if (t.name != name) continue;
        if (t.code == Code::String && !allow_strings) fail(what + " cannot hold strings (data type " + shown(w) + ")");
        return t;
      }
    }
    if (name == "bit") fail(what + " uses the data type \"bit\", which is not supported");
    std::string expected;
    for (const DataType& t : kTypes) {
      if (t.code == Code::String && !allow_strings) continue;
      expected += (expected.empty() ? "" : ", ") + std::string(t.name);
    }
    fail("unknown data type " + shown(w) + " for " + what + " (expected one of " + expected + ")");
  }

  // --- values ---------------------------------------------------------------------------------

  /// Checks that `values` values of `type` can follow and, in binary files, moves to the first
  /// data byte (past the rest of the keyword line). `claim` starts the message, e.g.
  /// "POINTS claims 27000 points of float".
  void begin_block(std::uint64_t values, const DataType& type, const std::string& claim) {
    if (binary_) {
      rest_of_line();
      const std::optional<std::uint64_t> bytes = multiply(values, static_cast<std::uint64_t>(type.bytes));
      if (!bytes || *bytes > remaining())
        fail_at_byte(claim + " (" + (bytes ? std::to_string(*bytes) : std::string("more than 2^64")) +
                         " bytes) but only " + std::to_string(remaining()) +
                         " bytes follow (the file is truncated or corrupt)",
                     pos_);
    } else if (values > remaining() / 2) {
      // Each ASCII value takes at least one character and one separator.
      fail(claim + " (" + std::to_string(values) + " values) but only " + std::to_string(remaining()) +
           " bytes follow, too few for that many ASCII values (the file is truncated or corrupt)");
    }
  }

  /// Parses one ASCII token as a value of `type` and hands it to `sink`; fails if it is not one.
  template <class Sink>
  void parse_ascii_value(std::string_view t, const DataType& type, std::uint64_t k, const std::string& block,
                         Sink& sink) {
    std::string_view digits = t;
    if (digits.size() > 1 && digits.front() == '+' && digits[1] != '-') digits.remove_prefix(1);
    const char* begin = digits.data();
    const char* end = digits.data() + digits.size();
    if (type.is_floating()) {
      const char first =
          digits.empty() ? '\0' : (digits.front() == '-' && digits.size() > 1 ? digits[1] : digits.front());
      if ((first < '0' || first > '9') && first != '.')
        fail("expected a number in " + block + " (value " + std::to_string(k + 1) + "), found " + shown(t) +
             (first == 'n' || first == 'N' || first == 'i' || first == 'I'
                  ? " (NaN and infinity cannot be read from ASCII legacy VTK files)"
                  : ""));
      double value = 0;
      std::errc ec{};
      const char* ptr = nullptr;
      if (type.code == Code::F32) {
        float f = 0;
        const auto r = std::from_chars(begin, end, f, std::chars_format::general);
        ec = r.ec;
        ptr = r.ptr;
        value = f;
      } else {
        const auto r = std::from_chars(begin, end, value, std::chars_format::general);
        ec = r.ec;
        ptr = r.ptr;
      }
      if (ec == std::errc::result_out_of_range && ptr == end) {
        if (!is_tiny_number(digits))
          fail("the value " + shown(t) + " in " + block + " is too large for " + std::string(type.name));
        value = digits.front() == '-' ? -0.0 : 0.0;  // underflow reads as zero, as in VTK
        ec = std::errc{};
      }
      if (ec != std::errc{} || ptr != end)
        fail("expected a number in " + block + " (value " + std::to_string(k + 1) + "), found " + shown(t));
      sink(k, value);
      return;
    }
    const auto [lo, hi] = ascii_range(type);
    if (!digits.empty() && digits.front() == '-') {
      std::int64_t v = 0;
      const auto [ptr, ec] = std::from_chars(begin, end, v);
      if (ec == std::errc{} && ptr == end) {
        if (v >= lo) {
          sink(k, v);
          return;
        }
      } else if (ec != std::errc::result_out_of_range || ptr != end) {
        fail("expected an integer in " + block + " (value " + std::to_string(k + 1) + "), found " + shown(t));
      }
    } else {
      std::uint64_t v = 0;
      const auto [ptr, ec] = std::from_chars(begin, end, v);
      if (ec == std::errc{} && ptr == end) {
        if (v <= hi) {
          if (v > static_cast<std::uint64_t>(std::numeric_limits<std::int64_t>::max())) {
            sink(k, Huge{v});
          } else {
            sink(k, static_cast<std::int64_t>(v));
          }
          return;
        }
      } else if (ec != std::errc::result_out_of_range || ptr != end) {
        fail("expected an integer in " + block + " (value " + std::to_string(k + 1) + "), found " + shown(t));
      }
    }
    fail("the value " + shown(t) + " in " + block + " is out of range for " + std::string(type.name));
  }

  /// Reads `count` numeric values of `type` (begin_block() has checked that they can be there) and
  /// calls `sink(k, value)` for each, `value` being a double (floating types), std::int64_t or Huge.
  template <class Sink>
  void read_values(const DataType& type, std::uint64_t count, const std::string& block, Sink&& sink) {
    if (!binary_) {
      for (std::uint64_t k = 0; k < count; ++k) {
        mark_consumed();
        const std::string_view t = word();
        if (t.empty())
          fail("the file ends inside " + block + " (expected " + std::to_string(count) + " values, found " +
               std::to_string(k) + ")");
        parse_ascii_value(t, type, k, block, sink);
      }
      return;
    }
    const auto bytes = static_cast<std::size_t>(type.bytes);
    for (std::uint64_t done = 0; done < count;) {
      mark_consumed();
      available(pos_ + bytes - 1);  // begin_block() checked that the file holds them
      const std::uint64_t n = std::min<std::uint64_t>(count - done, (end_ - pos_) / bytes);
      if (n == 0) fail_at_byte("the file ends inside " + block + " (the file is truncated)", pos_);
      decode_binary(type, reinterpret_cast<const std::uint8_t*>(pointer(pos_)), done, n, sink);
      pos_ += static_cast<std::size_t>(n) * bytes;
      done += n;
    }
  }

  /// Moves past `count` values of `type` that are not kept (begin_block() has checked that they can
  /// be there): unread in binary files, checked token by token in ASCII ones.
  void skip_values(const DataType& type, std::uint64_t count, const std::string& block) {
    if (!binary_) return read_values(type, count, block, [](std::uint64_t, auto) {});
    pos_ += static_cast<std::size_t>(count) * static_cast<std::size_t>(type.bytes);
    mark_consumed();
  }

  /// Decodes the big-endian binary values first … first+count−1 at p, calling sink(k, value).
  template <class Sink>
  static void decode_binary(const DataType& type, const std::uint8_t* p, std::uint64_t first, std::uint64_t count,
                            Sink& sink) {
    auto put = [&](std::uint64_t k, auto v) { sink(first + k, v); };
    auto be = [](const std::uint8_t* q, int n) {
      std::uint64_t u = 0;
      for (int i = 0; i < n; ++i) u = (u << 8) | q[i];
      return u;
    };
    switch (type.code) {
      case Code::F32:
        for (std::uint64_t k = 0; k < count; ++k) put(k, static_cast<double>(load_be_f32(p + 4 * k)));
        break;
      case Code::F64:
        for (std::uint64_t k = 0; k < count; ++k) {
          const std::uint64_t u = be(p + 8 * k, 8);
          double d;
          std::memcpy(&d, &u, 8);
          put(k, d);
        }
        break;
      case Code::U8:
        for (std::uint64_t k = 0; k < count; ++k) put(k, static_cast<std::int64_t>(p[k]));
        break;
      case Code::I8:
        for (std::uint64_t k = 0; k < count; ++k) put(k, static_cast<std::int64_t>(static_cast<std::int8_t>(p[k])));
        break;
      case Code::U16:
        for (std::uint64_t k = 0; k < count; ++k) put(k, static_cast<std::int64_t>(be(p + 2 * k, 2)));
        break;
      case Code::I16:
        for (std::uint64_t k = 0; k < count; ++k)
          put(k, static_cast<std::int64_t>(static_cast<std::int16_t>(static_cast<std::uint16_t>(be(p + 2 * k, 2)))));
        break;
      case Code::U32:
        for (std::uint64_t k = 0; k < count; ++k) put(k, static_cast<std::int64_t>(load_be_u32(p + 4 * k)));
        break;
      case Code::I32:
        for (std::uint64_t k = 0; k < count; ++k)
          put(k, static_cast<std::int64_t>(static_cast<std::int32_t>(load_be_u32(p + 4 * k))));
        break;
      case Code::I64:
        for (std::uint64_t k = 0; k < count; ++k) put(k, static_cast<std::int64_t>(be(p + 8 * k, 8)));
        break;
      case Code::U64:
        for (std::uint64_t k = 0; k < count; ++k) {
          const std::uint64_t u = be(p + 8 * k, 8);
          if (u > static_cast<std::uint64_t>(std::numeric_limits<std::int64_t>::max())) {
            put(k, Huge{u});
          } else {
            put(k, static_cast<std::int64_t>(u));
          }
        }
        break;
      case Code::String:
        break;  // never numeric
    }
  }

  /// The byte offset of binary value k of a block that starts at `start` (for messages).
  static std::size_t value_offset(std::size_t start, std::uint64_t k, int bytes) {
    return start + static_cast<std::size_t>(k) * static_cast<std::size_t>(bytes);
  }

  /// Skips `count` strings: binary ones carry a length prefix (its top two bits give its size:
  /// 11 one byte, 10 two, 01 four, 00 eight bytes; the rest is the length), ASCII ones are lines.
  void skip_strings(std::uint64_t count, const std::string& block) {
    if (count > remaining())
      fail(block + " claims " + std::to_string(count) + " strings but only " + std::to_string(remaining()) +
           " bytes follow (the file is truncated or corrupt)");
    rest_of_line();  // the keyword line
    for (std::uint64_t k = 0; k < count; ++k) {
      mark_consumed();
      if (!available(pos_))
        fail("the file ends inside " + block + " (expected " + std::to_string(count) + " strings, found " +
             std::to_string(k) + ")");
      if (!binary_) {
        rest_of_line();
        continue;
      }
      const auto first = static_cast<std::uint8_t>(at(pos_));
      const int header = (first & 0xC0) == 0xC0 ? 1 : (first & 0xC0) == 0x80 ? 2 : (first & 0xC0) == 0x40 ? 4 : 8;
      if (remaining() < static_cast<std::size_t>(header))
        fail_at_byte("the file ends inside the length of string " + std::to_string(k) + " of " + block, pos_);
      available(pos_ + static_cast<std::size_t>(header) - 1);
      std::uint64_t length = 0;
      for (int i = 0; i < header; ++i) length = (length << 8) | static_cast<std::uint8_t>(at(pos_ + i));
      length &= (header == 8 ? 0x3FFFFFFFFFFFFFFFull : (std::uint64_t{1} << (8 * header - 2)) - 1);
      if (length > remaining() - static_cast<std::size_t>(header))
        fail_at_byte("string " + std::to_string(k) + " of " + block + " claims " + std::to_string(length) +
                         " bytes but only " + std::to_string(remaining() - header) + " follow",
                     pos_);
      pos_ += static_cast<std::size_t>(header) + static_cast<std::size_t>(length);
    }
    mark_consumed();  // the last string too: skipped unread
  }

  // --- header ---------------------------------------------------------------------------------

  void parse_header() {
    const bool magic = available(kMagic.size() - 1) && std::string_view(pointer(0), kMagic.size()) == kMagic;
    if (!magic) fail_at_byte("not a legacy VTK file: it does not start with \"# vtk DataFile\"", 0);
    const std::string_view first = *rest_of_line();
    {
      // "# vtk DataFile Version <major>.<minor>"
      std::string_view rest = first.substr(kMagic.size());
      bool ok = rest.starts_with(" Version");
      if (ok) rest = trim(rest.substr(8));
      const std::size_t dot = rest.find('.');
      auto digits = [](std::string_view d) {
        return !d.empty() && d.size() <= 3 &&
               std::all_of(d.begin(), d.end(), [](char c) { return c >= '0' && c <= '9'; });
      };
      ok = ok && dot != std::string_view::npos && digits(rest.substr(0, dot)) && digits(rest.substr(dot + 1));
      if (!ok)
        throw IoError::at_line(
            path_, "the first line must be \"# vtk DataFile Version <major>.<minor>\", found " + shown(first), 1);
    }
    if (!rest_of_line())
      throw IoError::at_line(path_, "the file ends after its first line (expected a title, ASCII or BINARY, DATASET)",
                             1);
    const std::optional<std::string_view> mode = rest_of_line();
    const std::string mode_word = lower(trim(mode.value_or("")).substr(0, 16));
    if (mode_word.starts_with("binary")) {
      binary_ = true;
    } else if (!mode_word.starts_with("ascii")) {
      throw IoError::at_line(path_, "the third line must be ASCII or BINARY, found " + shown(trim(mode.value_or(""))),
                             3);
    }
    const std::string_view dataset = word();
    if (!is_keyword(dataset, "dataset"))
      fail(dataset.empty() ? std::string("the file ends before its DATASET line")
                           : "expected \"DATASET <type>\" after the header, found " + shown(dataset));
    const std::string_view type = required_word("the dataset type");
    if (is_keyword(type, "unstructured_grid")) {
      content_.unstructured = true;
    } else if (!is_keyword(type, "polydata")) {
      std::string upper(type.substr(0, 40));
      for (char& c : upper) c = static_cast<char>(std::toupper(static_cast<unsigned char>(c)));
      fail("legacy VTK dataset type " + shown(upper) + " is not supported (expected UNSTRUCTURED_GRID or POLYDATA)");
    }
  }

  // --- body -----------------------------------------------------------------------------------

  void parse_body() {
    Section section = Section::Geometry;
    while (true) {
      const std::string_view w = word();
      if (w.empty()) break;
      const std::string key = lower(w.substr(0, 32));
      if (key == "metadata") {
        skip_metadata();
      } else if (key == "point_data" || key == "cell_data") {
        const bool points = key == "point_data";
        const std::size_t at = token_pos_;
        const std::uint64_t line = token_line_;
        const std::uint64_t n =
            count_word("the number of values after " + std::string(points ? "POINT_DATA" : "CELL_DATA"));
        const std::uint64_t expected = points ? content_.points.size() : cells_read_;
        if (n != expected)
          fail(std::string(points ? "POINT_DATA" : "CELL_DATA") + " declares " + std::to_string(n) +
               " values but there are " + std::to_string(expected) + (points ? " points" : " cells"));
        if (n > 0 && !next_word_exists()) {
          token_pos_ = at;
          token_line_ = line;
          fail("the file ends right after \"" + std::string(points ? "POINT_DATA " : "CELL_DATA ") + std::to_string(n) +
               "\": the data of that section is missing (the file is truncated)");
        }
        section = points ? Section::PointData : Section::CellData;
        section_tuples_ = n;
      } else if (section == Section::Geometry) {
        parse_geometry_keyword(w, key);
      } else {
        parse_attribute(w, key, section == Section::PointData && attributes_);
      }
    }
    if (content_.unstructured && content_.cells.present && content_.has_cell_types &&
        content_.cell_types.size() != content_.cells.count() && for_mesh_)
      throw IoError(path_, "CELL_TYPES lists " + std::to_string(content_.cell_types.size()) +
                               " types but CELLS holds " + std::to_string(content_.cells.count()) + " cells");
  }

  bool next_word_exists() {
    const std::size_t pos = pos_;
    const std::uint64_t line = line_;
    skip_space();
    const bool exists = pos_ < size_;
    pos_ = pos;
    line_ = line;
    return exists;
  }

  /// METADATA (INFORMATION, COMPONENT_NAMES, ...) blocks end with an empty line; nothing in them is used.
  void skip_metadata() {
    rest_of_line();
    while (true) {
      mark_consumed();
      const std::optional<std::string_view> line = rest_of_line();
      if (!line || trim(*line).empty()) return;
    }
  }

  void parse_geometry_keyword(std::string_view w, const std::string& key) {
    if (key == "points") return read_points();
    if (key == "field") return read_field(false);
    if (content_.unstructured) {
      if (key == "cells") return read_cells(CellBlockKind::Cells, "CELLS");
      if (key == "cell_types") return read_cell_types();
    } else {
      if (key == "vertices") return read_cells(CellBlockKind::Vertices, "VERTICES");
      if (key == "lines") return read_cells(CellBlockKind::Lines, "LINES");
      if (key == "polygons") return read_cells(CellBlockKind::Polygons, "POLYGONS");
      if (key == "triangle_strips") return read_cells(CellBlockKind::Strips, "TRIANGLE_STRIPS");
    }
    fail("unknown keyword " + shown(w) + " in the " + (content_.unstructured ? "UNSTRUCTURED_GRID" : "POLYDATA") +
         " geometry (expected POINTS, " +
         (content_.unstructured ? "CELLS, CELL_TYPES" : "VERTICES, LINES, POLYGONS, TRIANGLE_STRIPS") +
         ", FIELD, POINT_DATA or CELL_DATA)");
  }

  void read_points() {
    const std::uint64_t n = count_word("the number of points after POINTS");
    const DataType& type = type_word("POINTS", false);
    const std::optional<std::uint64_t> values = multiply(n, 3);
    if (!values) fail("POINTS claims " + std::to_string(n) + " points, far more than any file holds");
    begin_block(*values, type, "POINTS claims " + std::to_string(n) + " points of " + std::string(type.name));
    auto points = surfrec::detail::prefaulted_vector<std::vector<Vec3f>>(static_cast<std::size_t>(n));
    float* out = points.empty() ? nullptr : &points[0].x;
    static_assert(sizeof(Vec3f) == 3 * sizeof(float), "Vec3f must be three packed floats");
    read_values(type, *values, "the POINTS block", [&](std::uint64_t k, auto v) {
      if constexpr (std::is_same_v<decltype(v), Huge>) {
        out[k] = static_cast<float>(v.value);
      } else {
        out[k] = static_cast<float>(v);
      }
    });
    content_.points = std::move(points);
    content_.has_points = true;
  }

  /// Reads `count` integers of a cell block into `out` (if given), calling `check(k, v)` for each.
  template <class Check>
  void read_cell_integers(const DataType& type, std::uint64_t count, const std::string& block,
                          std::vector<std::int64_t>* out, Check&& check) {
    const std::size_t start = pos_;
    if (out) out->reserve(out->size() + static_cast<std::size_t>(count));
    read_values(type, count, block, [&](std::uint64_t k, auto v) {
      if constexpr (std::is_same_v<decltype(v), double>) {
        // integer types only: unreachable
      } else if constexpr (std::is_same_v<decltype(v), Huge>) {
        cell_fail(block + " holds the value " + value_text(v) + ", too large for a cell", start, k, type);
      } else {
        check(k, v, start);
        if (out) out->push_back(v);
      }
    });
  }

  [[noreturn]] void cell_fail(const std::string& problem, std::size_t start, std::uint64_t k, const DataType& type) {
    if (binary_) fail_at_byte(problem, value_offset(start, k, type.bytes));
    fail(problem);
  }

  void read_cells(CellBlockKind kind, const char* keyword) {
    const std::string kw(keyword);
    const std::uint64_t first = count_word("the number of cells after " + kw);
    const std::uint64_t second = count_word("the size of the " + kw + " block");
    const std::string what = "the block \"" + kw + " " + std::to_string(first) + " " + std::to_string(second) + "\"";
    CellList* keep = nullptr;
    if (for_mesh_) {
      if (kind == CellBlockKind::Polygons) keep = &content_.polygons;
      if (kind == CellBlockKind::Strips) keep = &content_.strips;
      if (kind == CellBlockKind::Cells) keep = &content_.cells;
    }
    if (keep) *keep = CellList{};  // a repeated block replaces the earlier one, as in VTK

    if (next_word_is("offsets")) {
      // 5.x layout: "<KEYWORD> <offsets> <connectivity>", then OFFSETS and CONNECTIVITY arrays.
      word();
      const DataType& offsets_type = type_word("OFFSETS of " + kw, false);
      if (!offsets_type.is_integer())
        fail("OFFSETS of " + kw + " must be integers, not " + std::string(offsets_type.name));
      begin_block(first, offsets_type,
                  kw + " OFFSETS claims " + std::to_string(first) + " values of " + std::string(offsets_type.name));
      std::int64_t previous = 0;
      std::vector<std::int64_t>* offsets = nullptr;
      if (keep) {
        keep->offsets.clear();
        offsets = &keep->offsets;
      }
      read_cell_integers(offsets_type, first, "the OFFSETS of " + what, offsets,
                         [&](std::uint64_t k, std::int64_t v, std::size_t start) {
                           if ((k == 0 && v != 0) || v < previous || static_cast<std::uint64_t>(v) > second)
                             cell_fail(what + " has offset " + std::to_string(v) + " at " + std::to_string(k) +
                                           " (offsets must start at 0, never decrease and stay within " +
                                           std::to_string(second) + ")",
                                       start, k, offsets_type);
                           previous = v;
                         });
      if ((first > 0 && static_cast<std::uint64_t>(previous) != second) || (first == 0 && second != 0))
        fail(what + " has a last offset of " + std::to_string(previous) + ", not " + std::to_string(second));
      if (keep && keep->offsets.empty()) keep->offsets.push_back(0);
      const std::string_view c = word();
      if (!is_keyword(c, "connectivity"))
        fail(what + " must be followed by its OFFSETS and CONNECTIVITY arrays, found " + shown(c) +
             " instead of CONNECTIVITY");
      const DataType& ids_type = type_word("CONNECTIVITY of " + kw, false);
      if (!ids_type.is_integer())
        fail("CONNECTIVITY of " + kw + " must be integers, not " + std::string(ids_type.name));
      begin_block(second, ids_type,
                  kw + " CONNECTIVITY claims " + std::to_string(second) + " values of " + std::string(ids_type.name));
      read_cell_integers(ids_type, second, "the CONNECTIVITY of " + what, keep ? &keep->ids : nullptr,
                         [](std::uint64_t, std::int64_t, std::size_t) {});
      cells_read_ += first > 0 ? first - 1 : 0;
    } else {
      // Count-prefixed records: `first` cells "n i1 ... in", `second` integers in all.
      begin_block(second, kInt32, what + " claims " + std::to_string(second) + " integers");
      if (!keep && binary_) {  // particles: the cells are not read (4M vertex cells took 30 ms to check)
        skip_values(kInt32, second, what);
        cells_read_ += first;
        return;
      }
      std::uint64_t cells = 0, left_in_cell = 0;
      bool in_cell = false;
      // Filled by index, grown by doubling (so memory follows what was read, not what the header
      // claims) up to the most the block can hold: fewer than `second` ids, and first + 1 offsets
      // (a cell past the first-th fails before it is stored; each takes at least its count);
      // trimmed to what was read.
      const auto id_limit = static_cast<std::size_t>(second);
      const auto offset_limit = static_cast<std::size_t>(std::min(first, second)) + 1;
      std::size_t n_ids = 0, n_offsets = 1;
      const auto room_for = [](std::vector<std::int64_t>& values, std::size_t index, std::size_t limit) {
        if (index < values.size()) return;
        values.resize(std::min(limit, std::max<std::size_t>(2 * values.size(), std::size_t{1} << 16)));
      };
      read_cell_integers(kInt32, second, what, nullptr, [&](std::uint64_t k, std::int64_t v, std::size_t start) {
        if (in_cell) {
          if (keep) {
            room_for(keep->ids, n_ids, id_limit);
            keep->ids[n_ids++] = v;
          }
          if (--left_in_cell == 0) in_cell = false;
          return;
        }
        if (v < 0 || static_cast<std::uint64_t>(v) >= second - k)
          cell_fail(what + " has cell " + std::to_string(cells) + " with " + std::to_string(v) +
                        " points, more than the block holds",
                    start, k, kInt32);
        if (cells >= first)
          cell_fail(what + " holds more than its " + std::to_string(first) + " cells", start, k, kInt32);
        ++cells;
        if (keep) {
          room_for(keep->offsets, n_offsets, offset_limit);
          keep->offsets[n_offsets] = keep->offsets[n_offsets - 1] + v;
          ++n_offsets;
        }
        left_in_cell = static_cast<std::uint64_t>(v);
        in_cell = left_in_cell > 0;
      });
      if (cells != first)
        fail(what + " holds " + std::to_string(cells) + " cells in its " + std::to_string(second) + " integers, not " +
             std::to_string(first));
      if (keep) {
        keep->ids.resize(n_ids);
        keep->offsets.resize(n_offsets);
      }
      cells_read_ += first;
    }
    if (keep) keep->present = true;
  }

  void read_cell_types() {
    const std::uint64_t n = count_word("the number of cells after CELL_TYPES");
    begin_block(n, kInt32, "CELL_TYPES claims " + std::to_string(n) + " cells");
    content_.has_cell_types = true;
    if (!for_mesh_ && binary_) return skip_values(kInt32, n, "the CELL_TYPES block");  // particles: unread
    std::vector<std::int32_t> types;
    if (for_mesh_) types.reserve(static_cast<std::size_t>(n));
    const std::size_t start = pos_;
    read_values(kInt32, n, "the CELL_TYPES block", [&](std::uint64_t k, auto v) {
      if constexpr (std::is_same_v<decltype(v), std::int64_t>) {
        if (v < 0 || v > 255)
          cell_fail("CELL_TYPES holds the unknown cell type " + std::to_string(v), start, k, kInt32);
        if (for_mesh_) types.push_back(static_cast<std::int32_t>(v));
      }
    });
    content_.cell_types = std::move(types);
  }

  // --- data sections ----------------------------------------------------------------------------

  void parse_attribute(std::string_view w, const std::string& key, bool keep) {
    const std::uint64_t n = section_tuples_;
    if (key == "scalars") {
      const std::string name = decode_name(required_word("the name of a SCALARS section"));
      const std::string what = "SCALARS " + shown(name);
      const DataType& type = type_word(what, false);
      const std::string_view rest = trim(rest_of_line().value_or(""));
      std::uint64_t components = 1;
      if (!rest.empty()) {
        const auto [ptr, ec] = std::from_chars(rest.data(), rest.data() + rest.size(), components);
        if (ec != std::errc{} || ptr != rest.data() + rest.size() || components < 1)
          fail(what + " has a malformed component count " + shown(rest) + " (expected a positive integer)");
      }
      if (!is_keyword(word(), "lookup_table"))
        fail(what + " must be followed by \"LOOKUP_TABLE <name>\" (use \"LOOKUP_TABLE default\")");
      required_word("the lookup table name of " + what);
      return read_array(name, type, components, n, keep, false);
    }
    if (key == "color_scalars") {
      const std::string name = decode_name(required_word("the name of a COLOR_SCALARS section"));
      const std::uint64_t components = count_word("the number of values per point of COLOR_SCALARS " + shown(name));
      if (components < 1) fail("COLOR_SCALARS " + shown(name) + " must have at least one value per point");
      return read_color_scalars(name, components, n, keep);
    }
    if (key == "lookup_table") {
      const std::string name = decode_name(required_word("the name of a LOOKUP_TABLE"));
      const std::uint64_t size = count_word("the number of colours of LOOKUP_TABLE " + shown(name));
      const std::optional<std::uint64_t> values = multiply(size, 4);
      if (!values) fail("LOOKUP_TABLE " + shown(name) + " claims far more colours than any file holds");
      const DataType& type = binary_ ? kUnsignedChar : kFloat;
      const std::string what = "LOOKUP_TABLE " + shown(name);
      begin_block(*values, type, what + " claims " + std::to_string(size) + " colours");
      skip_values(type, *values, what);
      return;
    }
    struct Fixed {
      const char* key;
      const char* keyword;
      int components;  // 0: read from the line (TEXTURE_COORDINATES)
      bool normals;
      bool strings;
    };
    static constexpr Fixed kFixed[] = {{"vectors", "VECTORS", 3, false, false},
                                       {"normals", "NORMALS", 3, true, false},
                                       {"tensors", "TENSORS", 9, false, false},
                                       {"tensors6", "TENSORS6", 6, false, false},
                                       {"texture_coordinates", "TEXTURE_COORDINATES", 0, false, false},
                                       {"global_ids", "GLOBAL_IDS", 1, false, false},
                                       {"pedigree_ids", "PEDIGREE_IDS", 1, false, true},
                                       {"edge_flags", "EDGE_FLAGS", 1, false, false}};
    for (const Fixed& f : kFixed) {
      if (key != f.key) continue;
      const std::string name = decode_name(required_word(std::string("the name of a ") + f.keyword + " section"));
      const std::string what = std::string(f.keyword) + " " + shown(name);
      std::uint64_t components = static_cast<std::uint64_t>(f.components);
      if (components == 0) {
        components = count_word("the dimension of " + what);
        if (components < 1 || components > 3)
          fail(what + " has dimension " + std::to_string(components) + " (expected 1, 2 or 3)");
      }
      const DataType& type = type_word(what, f.strings);
      return read_array(name, type, components, n, keep, f.normals);
    }
    if (key == "field") return read_field(keep);
    fail("unknown keyword " + shown(w) +
         " in a data section (expected SCALARS, COLOR_SCALARS, LOOKUP_TABLE, "
         "VECTORS, NORMALS, TEXTURE_COORDINATES, TENSORS, FIELD, POINT_DATA or CELL_DATA; does the previous block "
         "hold more values than it declares?)");
  }

  /// FIELD <name> <arrays>, then per array "<name> <components> <tuples> <type>" and its values.
  void read_field(bool keep) {
    const std::string field = decode_name(required_word("the name of a FIELD"));
    const std::uint64_t arrays = count_word("the number of arrays of FIELD " + shown(field));
    for (std::uint64_t i = 0; i < arrays;) {
      const std::string_view w = word();
      if (w.empty())
        fail("the file ends inside FIELD " + shown(field) + " after " + std::to_string(i) + " of its " +
             std::to_string(arrays) + " arrays (the file is truncated)");
      if (is_keyword(w, "metadata")) {
        skip_metadata();
        continue;
      }
      ++i;
      if (w == "NULL_ARRAY") continue;
      const std::string name = decode_name(w);
      const std::string what = "FIELD array " + shown(name);
      const std::uint64_t components = count_word("the number of components of " + what);
      const std::uint64_t tuples = count_word("the number of tuples of " + what);
      if (components < 1) fail(what + " has no components");
      const DataType& type = type_word(what, true);
      read_array(name, type, components, tuples, keep, false);
    }
  }

  /// Reads (or skips) one array of `components` × `tuples` values and records it as a point array.
  void read_array(const std::string& name, const DataType& type, std::uint64_t components, std::uint64_t tuples,
                  bool keep, bool normals) {
    const std::string what = "array " + shown(name);
    const std::optional<std::uint64_t> values = multiply(components, tuples);
    if (!values)
      fail(what + " claims " + std::to_string(components) + " components of " + std::to_string(tuples) +
           " tuples, far more than any file holds");
    if (type.code == Code::String) {
      skip_strings(*values, what);
      if (keep)
        add_array(PointArray{name,
                             false,
                             false,
                             false,
                             static_cast<int>(std::min<std::uint64_t>(components, 1 << 30)),
                             tuples,
                             {},
                             {}},
                  false);
      return;
    }
    begin_block(*values, type, what + " claims " + std::to_string(*values) + " values of " + std::string(type.name));
    PointArray array;
    array.name = name;
    array.numeric = true;
    array.floating = type.is_floating();
    array.components = static_cast<int>(std::min<std::uint64_t>(components, 1 << 30));
    array.tuples = tuples;
    array.usable = keep && components >= 1 && components <= 4;
    if (!array.usable) {
      skip_values(type, *values, what);
      if (keep) add_array(std::move(array), normals);
      return;
    }
    Attribute& a = array.attribute;
    a.name = name;
    a.components = array.components;
    if (array.floating) {
      a.type = ScalarType::Float32;
      a.floats.resize(static_cast<std::size_t>(*values));
      float* out = a.floats.data();
      read_values(type, *values, what, [&](std::uint64_t k, auto v) {
        if constexpr (std::is_same_v<decltype(v), double>) out[k] = static_cast<float>(v);
      });
    } else {
      a.type = ScalarType::Int32;
      a.ints.resize(static_cast<std::size_t>(*values));
      std::int32_t* out = a.ints.data();
      std::string& error = array.range_error;
      read_values(type, *values, what, [&](std::uint64_t k, auto v) {
        using V = decltype(v);
        if constexpr (std::is_same_v<V, std::int64_t>) {
          if (v >= std::numeric_limits<std::int32_t>::min() && v <= std::numeric_limits<std::int32_t>::max()) {
            out[k] = static_cast<std::int32_t>(v);
            return;
          }
        }
        if constexpr (!std::is_same_v<V, double>) {
          if (error.empty())
            error = "point array " + shown(name) + " holds " + value_text(v) + " at point " +
                    std::to_string(k / components) + ", which does not fit a 32-bit signed integer";
        }
      });
    }
    add_array(std::move(array), normals);
  }

  /// COLOR_SCALARS: bytes in binary files, floats in [0, 1] in ASCII ones (scaled to bytes as VTK does).
  void read_color_scalars(const std::string& name, std::uint64_t components, std::uint64_t tuples, bool keep) {
    const std::string what = "COLOR_SCALARS " + shown(name);
    const std::optional<std::uint64_t> values = multiply(components, tuples);
    if (!values) fail(what + " claims far more values than any file holds");
    const DataType& type = binary_ ? kUnsignedChar : kFloat;
    begin_block(*values, type, what + " claims " + std::to_string(*values) + " values");
    PointArray array;
    array.name = name;
    array.numeric = true;
    array.components = static_cast<int>(std::min<std::uint64_t>(components, 1 << 30));
    array.tuples = tuples;
    array.usable = keep && components <= 4;
    if (!array.usable) {
      skip_values(type, *values, what);
    } else {
      Attribute& a = array.attribute;
      a.name = name;
      a.type = ScalarType::Int32;
      a.components = array.components;
      a.ints.resize(static_cast<std::size_t>(*values));
      std::int32_t* out = a.ints.data();
      read_values(type, *values, what, [&](std::uint64_t k, auto v) {
        if constexpr (std::is_same_v<decltype(v), double>) {
          // value * 255 + 0.5, truncated and wrapped to a byte (VTK's conversion)
          const float scaled = static_cast<float>(v) * 255.0f + 0.5f;
          const double clamped = std::clamp(static_cast<double>(scaled), -2147483648.0, 2147483647.0);
          out[k] = static_cast<std::uint8_t>(static_cast<std::int64_t>(clamped) & 0xff);
        } else if constexpr (std::is_same_v<decltype(v), std::int64_t>) {
          out[k] = static_cast<std::int32_t>(v);
        }
      });
    }
    if (keep) add_array(std::move(array), false);
  }

  /// Adds a point array; like VTK's point data, an array with the name of an earlier one replaces it.
  void add_array(PointArray&& array, bool normals) {
    std::size_t index = content_.arrays.size();
    const auto found = index_by_name_.find(array.name);
    if (found != index_by_name_.end()) {
      index = found->second;
      content_.arrays[index] = std::move(array);
    } else {
      index_by_name_.emplace(array.name, index);
      content_.arrays.push_back(std::move(array));
    }
    if (normals && !content_.active_normals) content_.active_normals = index;
  }

  static constexpr std::size_t kChunk = std::size_t{1} << 20;
  const char* window_;
  std::size_t base_ = 0;       // file offset of window_[0]
  std::size_t end_;            // file offset one past the window's last byte
  std::size_t keep_from_ = 0;  // the window never drops bytes from here on
  std::size_t size_;           // of the whole data
  SequentialFile* file_ = nullptr;
  std::unique_ptr<char[]> buffer_;
  std::size_t capacity_ = 0;
  std::size_t pos_ = 0;
  std::uint64_t line_ = 1;
  std::size_t token_pos_ = 0;
  std::uint64_t token_line_ = 1;
  const fs::path& path_;
  bool for_mesh_;
  bool attributes_;
  bool binary_ = false;
  std::uint64_t section_tuples_ = 0;
  std::uint64_t cells_read_ = 0;
  LegacyContent content_;
  std::unordered_map<std::string, std::size_t> index_by_name_;
};

// ---------------------------------------------------------------------------------------------
// Conversion

/// Every usable point array except `skip`, checked against the point count.
std::vector<Attribute> attributes_of(LegacyContent& content, const fs::path& path,
                                     std::optional<std::size_t> skip = std::nullopt) {
  const std::uint64_t n = content.points.size();
  std::vector<Attribute> out;
  for (std::size_t i = 0; i < content.arrays.size(); ++i) {
    PointArray& a = content.arrays[i];
    if (!a.usable || (skip && *skip == i)) continue;
    const std::string name = a.name.empty() ? "unnamed_" + std::to_string(i) : a.name;
    if (a.tuples != n)
      throw IoError(path, "point array \"" + name + "\" has " + std::to_string(a.tuples) + " values but there are " +
                              std::to_string(n) + " points (the file may be truncated or corrupt)");
    if (!a.range_error.empty()) throw IoError(path, a.range_error);
    a.attribute.name = name;
    out.push_back(std::move(a.attribute));
  }
  return out;
}

ParticleSet to_particles(LegacyContent&& content, const fs::path& path) {
  if (content.points.empty())
    throw IoError(path, content.has_points ? "contains no points" : "contains no points (there is no POINTS block)");
  ParticleSet out;
  out.attributes = attributes_of(content, path);
  out.positions = std::move(content.points);
  return out;
}

/// Collects triangles and quads from cells, checking their point indices.
class Triangulator {
 public:
  Triangulator(TriangleMesh& out, std::uint64_t points, const fs::path& path)
      : out_(out.triangles), quads_(out.quads), points_(points), path_(path) {}

  /// A polygon: 4 points give a quad, others are fanned.
  void fan(const std::int64_t* ids, std::size_t n, std::uint64_t cell) {
    check(ids, n, cell);
    if (n == 4) {
      quads_.push_back({static_cast<std::uint32_t>(ids[0]), static_cast<std::uint32_t>(ids[1]),
                        static_cast<std::uint32_t>(ids[2]), static_cast<std::uint32_t>(ids[3])});
      return;
    }
    for (std::size_t j = 1; j + 1 < n; ++j) add(ids[0], ids[j], ids[j + 1]);
  }
  void strip(const std::int64_t* ids, std::size_t n, std::uint64_t cell) {
    check(ids, n, cell);
    for (std::size_t j = 0; j + 2 < n; ++j) {
      if (j % 2 == 0) {
        add(ids[j], ids[j + 1], ids[j + 2]);
      } else {
        add(ids[j + 1], ids[j], ids[j + 2]);
      }
    }
  }

 private:
  void check(const std::int64_t* ids, std::size_t n, std::uint64_t cell) const {
    for (std::size_t j = 0; j < n; ++j) {
      if (ids[j] < 0 || static_cast<std::uint64_t>(ids[j]) >= points_)
        throw IoError(path_, "cell " + std::to_string(cell) + " refers to point " + std::to_string(ids[j]) +
                                 " but there are only " + std::to_string(points_) + " points");
    }
  }
  void add(std::int64_t a, std::int64_t b, std::int64_t c) {
    out_.push_back({static_cast<std::uint32_t>(a), static_cast<std::uint32_t>(b), static_cast<std::uint32_t>(c)});
  }
  std::vector<std::array<std::uint32_t, 3>>& out_;
  std::vector<std::array<std::uint32_t, 4>>& quads_;
  std::uint64_t points_;
  const fs::path& path_;
};

template <class F>
void for_each_cell(const CellList& cells, F&& f) {
  for (std::uint64_t c = 0; c < cells.count(); ++c) {
    const auto begin = static_cast<std::size_t>(cells.offsets[c]);
    const auto end = static_cast<std::size_t>(cells.offsets[c + 1]);
    f(cells.ids.data() + begin, end - begin, c);
  }
}

TriangleMesh to_mesh(LegacyContent&& content, const fs::path& path) {
  if (!content.has_points) throw IoError(path, "contains no POINTS block");
  const std::uint64_t n = content.points.size();
  if (n > std::numeric_limits<std::uint32_t>::max())
    throw IoError(path, "has more points than a mesh can index with 32 bits");
  TriangleMesh mesh;
  Triangulator triangles(mesh, n, path);
  if (!content.unstructured) {
    for_each_cell(content.polygons,
                  [&](const std::int64_t* ids, std::size_t k, std::uint64_t c) { triangles.fan(ids, k, c); });
    for_each_cell(content.strips,
                  [&](const std::int64_t* ids, std::size_t k, std::uint64_t c) { triangles.strip(ids, k, c); });
  } else if (content.cells.present && content.has_cell_types) {
    std::uint64_t volume_cells = 0;
    for_each_cell(content.cells, [&](const std::int64_t* ids, std::size_t k, std::uint64_t c) {
      switch (content.cell_types[static_cast<std::size_t>(c)]) {
        case 5:  // triangle
        case 9:  // quad
        case 7:  // polygon
          triangles.fan(ids, k, c);
          break;
        case 6:
          triangles.strip(ids, k, c);
          break;  // triangle strip
        case 0:   // empty cell
        case 1:   // vertex
        case 2:   // poly-vertex
        case 3:   // line
        case 4:
          break;  // poly-line
        default:
          ++volume_cells;
      }
    });
    if (volume_cells > 0)
      throw IoError(path, "holds " + std::to_string(volume_cells) +
                              " cells that are neither surface polygons, lines nor vertices; only surface meshes are "
                              "supported");
  }

  // Normals: the active NORMALS, else an array called "Normals"; 3 floating components.
  std::optional<std::size_t> normals = content.active_normals;
  if (!normals) {
    for (std::size_t i = 0; i < content.arrays.size(); ++i)
      if (content.arrays[i].name == "Normals") normals = i;
  }
  if (normals) {
    const PointArray& a = content.arrays[*normals];
    if (!a.numeric || !a.floating || a.components != 3 || !a.usable) normals.reset();
  }
  if (normals) {
    const PointArray& a = content.arrays[*normals];
    if (a.tuples != n)
      throw IoError(path, "the normals array has " + std::to_string(a.tuples) + " values but there are " +
                              std::to_string(n) + " points");
    mesh.normals.resize(static_cast<std::size_t>(n));
    for (std::size_t i = 0; i < mesh.normals.size(); ++i)
      mesh.normals[i] = {a.attribute.floats[3 * i], a.attribute.floats[3 * i + 1], a.attribute.floats[3 * i + 2]};
  }
  mesh.attributes = attributes_of(content, path, normals);
  mesh.vertices = std::move(content.points);
  return mesh;
}

// ---------------------------------------------------------------------------------------------
// The formats

class VtkLegacyParticleFormat final : public ParticleFormat {
 public:
  std::string name() const override { return "vtk"; }
  std::vector<std::string> extensions() const override { return {".vtk"}; }
  bool sniff(std::string_view head) const override { return head.starts_with(kMagic); }
  ParticleSet read(const fs::path& path) const override { return read_with(path, ReadOptions{}); }
  ParticleSet read_with(const fs::path& path, const ReadOptions& options) const override {
    SequentialFile file(path);
    return to_particles(Parser(file, path, false, options.attributes).parse(), path);
  }
  bool can_parse_memory() const override { return true; }
  ParticleSet parse(std::span<const std::uint8_t> bytes, const fs::path& name) const override {
    return to_particles(Parser(bytes, name, false).parse(), name);
  }
};

class VtkLegacyMeshFormat final : public MeshFormat {
 public:
  std::string name() const override { return "vtk"; }
  std::vector<std::string> extensions() const override { return {".vtk"}; }
  bool can_read() const override { return true; }
  bool can_write() const override { return true; }
  TriangleMesh read(const fs::path& path) const override {
    SequentialFile file(path);
    return to_mesh(Parser(file, path, true).parse(), path);
  }
  bool can_parse_memory() const override { return true; }
  TriangleMesh parse(std::span<const std::uint8_t> bytes, const fs::path& name) const override {
    return to_mesh(Parser(bytes, name, true).parse(), name);
  }
  void write(const TriangleMesh& mesh, const fs::path& path, const MeshWriteOptions& options) const override {
    writer_->write(mesh, path, options);
  }

 private:
  std::unique_ptr<MeshFormat> writer_ = make_vtk_legacy_mesh_writer();
};

}  // namespace

std::unique_ptr<ParticleFormat> make_vtk_legacy_particle_format() {
  return std::make_unique<VtkLegacyParticleFormat>();
}

std::unique_ptr<MeshFormat> make_vtk_legacy_mesh_format() {
  return std::make_unique<VtkLegacyMeshFormat>();
}

}  // namespace surfrec::io::detail
