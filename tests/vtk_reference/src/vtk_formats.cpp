// VTK-backed particle and mesh formats (.vtk legacy, .vtu/.vtp XML).
//
// VTK readers report problems by printing and returning whatever they managed to read. Here every
// read runs inside a MessageCapture, which collects VTK's errors and warnings on this thread; any
// of them, a point count that differs from the file header, an array shorter than the point count
// or an empty result becomes an IoError.

#include "surfrec/io/vtk_formats.hpp"
#include "surfrec/io/vtk_reference_reader.hpp"
#include "surfrec/io/file_util.hpp"

#include <algorithm>
#include <cctype>
#include <charconv>
#include <cstdint>
#include <exception>
#include <filesystem>
#include <fstream>
#include <limits>
#include <mutex>
#include <new>
#include <optional>
#include <string>
#include <string_view>
#include <type_traits>
#include <utility>
#include <vector>

#include <vtkAOSDataArrayTemplate.h>
#include <vtkCellArray.h>
#include <vtkCellArrayIterator.h>
#include <vtkCellType.h>
#include <vtkDataArray.h>
#include <vtkFloatArray.h>
#include <vtkIntArray.h>
#include <vtkLogger.h>
#include <vtkNew.h>
#include <vtkOutputWindow.h>
#include <vtkPLYReader.h>
#include <vtkPointData.h>
#include <vtkPoints.h>
#include <vtkPolyData.h>
#include <vtkPolyDataReader.h>
#include <vtkSetGet.h>
#include <vtkSmartPointer.h>
#include <vtkTypeInt32Array.h>
#include <vtkTypeInt64Array.h>
#include <vtkUnstructuredGrid.h>
#include <vtkUnstructuredGridReader.h>
#include <vtkXMLPolyDataReader.h>
#include <vtkXMLPolyDataWriter.h>
#include <vtkXMLUnstructuredGridReader.h>

#include "surfrec/core/error.hpp"

namespace surfrec::io {
namespace {

namespace fs = std::filesystem;

// ---------------------------------------------------------------------------------------------
// Silencing VTK and collecting its messages

/// Messages VTK emitted on this thread while a MessageCapture was active.
struct VtkMessages {
  std::vector<std::string> errors;
  std::vector<std::string> warnings;
};

thread_local VtkMessages* t_capture = nullptr;

/// "ERROR: In /path/vtkFoo.cxx, line 12\nvtkFoo (0x55d0): Something failed!\n\n" -> "Something failed!"
std::string clean_vtk_message(std::string_view text) {
  if (text.starts_with("ERROR: In ") || text.starts_with("Warning: In ") ||
      text.starts_with("Generic Warning: In ")) {
    const auto eol = text.find('\n');
    text = eol == std::string_view::npos ? std::string_view{} : text.substr(eol + 1);
  }
  // Drop the "ClassName (0x1234abcd): " prefix.
  const auto open = text.find(" (0x");
  if (open != std::string_view::npos && open < 80) {
    const auto close = text.find("): ", open);
    if (close != std::string_view::npos) text = text.substr(close + 3);
  }
  std::string out;
  out.reserve(text.size());
  for (const char c : text) {
    const bool space = c == '\n' || c == '\r' || c == '\t' || c == ' ';
    if (space) {
      if (!out.empty() && out.back() != ' ') out.push_back(' ');
    } else {
      out.push_back(c);
    }
  }
  while (!out.empty() && out.back() == ' ') out.pop_back();
  return out;
}

/// Replaces VTK's console output window: hands messages to the active capture, drops the rest.
class CapturingOutputWindow : public vtkOutputWindow {
 public:
  vtkTypeMacro(CapturingOutputWindow, vtkOutputWindow)
  static CapturingOutputWindow* New() {
    auto* window = new CapturingOutputWindow;
    window->InitializeObjectBase();
    return window;
  }
  void DisplayText(const char*) override {}
  void DisplayErrorText(const char* text) override { record(text, true); }
  void DisplayWarningText(const char* text) override { record(text, false); }
  void DisplayGenericWarningText(const char* text) override { record(text, false); }
  void DisplayDebugText(const char*) override {}

 private:
  CapturingOutputWindow() = default;
  static void record(const char* text, bool error) {
    if (t_capture == nullptr || text == nullptr) return;
    std::string message = clean_vtk_message(text);
    if (message.empty()) return;
    (error ? t_capture->errors : t_capture->warnings).push_back(std::move(message));
  }
};

void quiet_vtk() {
  static std::once_flag once;
  std::call_once(once, [] {
    vtkLogger::SetStderrVerbosity(vtkLogger::VERBOSITY_OFF);
    vtkSmartPointer<CapturingOutputWindow> window = vtkSmartPointer<CapturingOutputWindow>::New();
    vtkOutputWindow::SetInstance(window);
  });
}

/// Collects VTK's messages on this thread for its lifetime.
class MessageCapture {
 public:
  MessageCapture() : previous_(t_capture) {
    quiet_vtk();
    t_capture = &messages_;
  }
  ~MessageCapture() { t_capture = previous_; }
  MessageCapture(const MessageCapture&) = delete;
  MessageCapture& operator=(const MessageCapture&) = delete;

  /// Throws an IoError if VTK reported an error, or a warning other than a version note.
  void throw_if_failed(const fs::path& path, std::string_view action) const {
    std::vector<std::string> problems;
    auto add = [&](std::string message) {
      // VTK appends " for file: <name>" to some messages; the IoError names the file already.
      const auto suffix = message.find(" for file: ");
      if (suffix != std::string::npos) message.erase(suffix);
      if (std::find(problems.begin(), problems.end(), message) == problems.end()) problems.push_back(message);
    };
    for (const auto& e : messages_.errors) add(e);
    for (const auto& w : messages_.warnings) {
      // "Reading file version 5.2 with older reader version 5.1" and its XML counterpart are notes.
      if (w.find("version") == std::string::npos) add(w);
    }
    if (problems.empty()) return;
    std::string text = std::string(action) + " failed (the file may be truncated or corrupt): ";
    const std::size_t shown = std::min<std::size_t>(problems.size(), 3);
    for (std::size_t i = 0; i < shown; ++i) {
      if (i > 0) text += "; ";
      text += problems[i];
    }
    if (problems.size() > shown) text += "; and " + std::to_string(problems.size() - shown) + " more";
    throw IoError(path, text);
  }

 private:
  VtkMessages* previous_;
  VtkMessages messages_;
};

// ---------------------------------------------------------------------------------------------
// Files

/// VTK takes file names as UTF-8 char strings.
std::string vtk_file_name(const fs::path& path) {
  const std::u8string u = path.u8string();
  return std::string(u.begin(), u.end());
}

std::string lower(std::string_view s) {
  std::string out(s);
  for (char& c : out) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  return out;
}

std::string extension_of(const fs::path& path) { return lower(path.extension().string()); }

/// Throws unless `path` names an existing regular file; returns its size.
std::uintmax_t require_regular_file(const fs::path& path) {
  std::error_code ec;
  const fs::file_status status = fs::status(path, ec);
  if (!fs::exists(status)) throw IoError(path, ec && ec != std::errc::no_such_file_or_directory
                                                   ? "cannot be accessed: " + ec.message()
                                                   : std::string("file not found"));
  if (fs::is_directory(status)) throw IoError(path, "is a directory, not a file");
  if (!fs::is_regular_file(status)) throw IoError(path, "is not a regular file");
  const std::uintmax_t size = fs::file_size(path, ec);
  if (ec) throw IoError(path, "cannot be accessed: " + ec.message());
  return size;
}

/// The first `max_bytes` bytes of the file.
std::string read_head(const fs::path& path, std::size_t max_bytes) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw IoError(path, "cannot be opened for reading");
  std::string head(max_bytes, '\0');
  in.read(head.data(), static_cast<std::streamsize>(max_bytes));
  head.resize(static_cast<std::size_t>(in.gcount()));
  return head;
}

/// The last `max_bytes` bytes of the file (fewer if it is shorter).
std::string read_tail(const fs::path& path, std::uintmax_t file_size, std::size_t max_bytes) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw IoError(path, "cannot be opened for reading");
  const std::uintmax_t n = std::min<std::uintmax_t>(file_size, max_bytes);
  in.seekg(static_cast<std::streamoff>(file_size - n));
  std::string tail(static_cast<std::size_t>(n), '\0');
  in.read(tail.data(), static_cast<std::streamsize>(n));
  tail.resize(static_cast<std::size_t>(in.gcount()));
  return tail;
}

// ---------------------------------------------------------------------------------------------
// Legacy header

constexpr std::string_view kLegacyMagic = "# vtk DataFile";

/// What the text lines at the start of a legacy file declare.
struct LegacyHeader {
  bool binary = false;
  std::string dataset;                   ///< upper case, e.g. "UNSTRUCTURED_GRID"
  std::optional<std::uint64_t> points;   ///< from the first POINTS line, if it is in the head
};

std::string trim(std::string_view s) {
  while (!s.empty() && std::isspace(static_cast<unsigned char>(s.front()))) s.remove_prefix(1);
  while (!s.empty() && std::isspace(static_cast<unsigned char>(s.back()))) s.remove_suffix(1);
  return std::string(s);
}

std::vector<std::string> split_words(std::string_view s) {
  std::vector<std::string> words;
  std::size_t i = 0;
  while (i < s.size()) {
    while (i < s.size() && std::isspace(static_cast<unsigned char>(s[i]))) ++i;
    const std::size_t start = i;
    while (i < s.size() && !std::isspace(static_cast<unsigned char>(s[i]))) ++i;
    if (i > start) words.emplace_back(s.substr(start, i - start));
  }
  return words;
}

bool is_text_line(std::string_view line) {
  return std::all_of(line.begin(), line.end(), [](char c) {
    const auto u = static_cast<unsigned char>(c);
    return u == '\t' || u == '\r' || (u >= 0x20 && u < 0x7f);
  });
}

/// Bytes per value of a legacy data type name, or 0 if unknown.
std::uint64_t legacy_type_size(const std::string& type) {
  if (type == "float" || type == "int" || type == "unsigned_int" || type == "vtktypeint32" ||
      type == "vtktypeuint32")
    return 4;
  if (type == "double" || type == "vtktypeint64" || type == "vtktypeuint64") return 8;
  if (type == "short" || type == "unsigned_short") return 2;
  if (type == "char" || type == "unsigned_char") return 1;
  return 0;
}

/// A file cut right after a section's keyword line ("POINT_DATA 27000") reads without complaint
/// from VTK; such a line is never the last one of a complete file.
void check_legacy_tail(const fs::path& path, std::uintmax_t file_size) {
  const std::string tail = trim(read_tail(path, file_size, 256));
  const std::size_t newline = tail.rfind('\n');
  const std::string_view last_line = std::string_view(tail).substr(newline == std::string::npos ? 0 : newline + 1);
  if (!is_text_line(last_line)) return;
  const std::vector<std::string> words = split_words(last_line);
  if (words.empty() || (words.size() >= 2 && words[1] == "0")) return;  // "POINTS 0 float" needs no data
  static const char* const kNeedData[] = {
      "points",  "cells",   "cell_types", "offsets",         "connectivity",  "vertices",
      "lines",   "polygons", "triangle_strips", "point_data", "cell_data",    "field",
      "scalars", "lookup_table", "vectors", "normals",       "color_scalars", "texture_coordinates",
      "tensors", "tensors6"};
  const std::string keyword = lower(words[0]);
  for (const char* k : kNeedData) {
    if (keyword == k)
      throw IoError(path, "file is truncated: it ends with the line \"" + std::string(last_line) +
                              "\" and no data after it");
  }
}

// ---------------------------------------------------------------------------------------------
// Legacy cell sections

/// Cursor over the integers of a legacy cell block, ASCII or big-endian binary.
class LegacyIntegers {
 public:
  LegacyIntegers(const std::vector<std::uint8_t>& bytes, std::size_t pos, bool binary, std::size_t width)
      : bytes_(bytes), pos_(pos), binary_(binary), width_(width) {}
  /// The next value, or nullopt at the end of the file or a malformed token.
  std::optional<std::int64_t> next() {
    if (binary_) {
      if (bytes_.size() - pos_ < width_) return std::nullopt;
      std::uint64_t u = 0;
      for (std::size_t k = 0; k < width_; ++k) u = (u << 8) | bytes_[pos_ + k];
      pos_ += width_;
      if (width_ == 4) return static_cast<std::int32_t>(static_cast<std::uint32_t>(u));
      return static_cast<std::int64_t>(u);
    }
    while (pos_ < bytes_.size() && std::isspace(bytes_[pos_])) ++pos_;
    const char* begin = reinterpret_cast<const char*>(bytes_.data()) + pos_;
    const char* end = reinterpret_cast<const char*>(bytes_.data()) + bytes_.size();
    std::int64_t v = 0;
    const auto [ptr, ec] = std::from_chars(begin, end, v);
    if (ec != std::errc{}) return std::nullopt;
    pos_ += static_cast<std::size_t>(ptr - begin);
    return v;
  }
  /// Moves past the rest of the current line (after a binary block: its newline).
  void skip_line() {
    while (pos_ < bytes_.size() && bytes_[pos_] != '\n') ++pos_;
    if (pos_ < bytes_.size()) ++pos_;
  }
  std::size_t offset() const { return pos_; }

 private:
  const std::vector<std::uint8_t>& bytes_;
  std::size_t pos_;
  bool binary_;
  std::size_t width_;
};

/// The text line starting at `pos` (without its newline), or empty if it is not text.
std::string_view line_at(const std::vector<std::uint8_t>& bytes, std::size_t pos) {
  std::size_t end = pos;
  while (end < bytes.size() && bytes[end] != '\n' && end - pos < 256) ++end;
  const std::string_view line(reinterpret_cast<const char*>(bytes.data()) + pos, end - pos);
  return is_text_line(line) ? line : std::string_view{};
}

/// VTK's legacy reader (9.1) walks cell blocks by the point counts they contain without checking
/// them against the block's declared size, and reads past its buffer when they disagree. Every
/// CELLS, VERTICES, LINES, POLYGONS and TRIANGLE_STRIPS block is therefore checked here first:
/// the data must be in the file, each cell's points must lie inside the block, and the cells must
/// fill it exactly (files of version 5 and later: OFFSETS must start at 0, not decrease and end at
/// the CONNECTIVITY size).
void check_legacy_cells(const fs::path& path, const std::vector<std::uint8_t>& bytes, bool binary) {
  static const char* const kCellBlocks[] = {"cells", "vertices", "lines", "polygons", "triangle_strips"};
  const std::string_view first = line_at(bytes, 0);
  const std::size_t version_at = first.find("Version ");
  int major = 0;
  if (version_at != std::string_view::npos)
    std::from_chars(first.data() + version_at + 8, first.data() + first.size(), major);
  const bool offsets_layout = major >= 5;  // as VTK decides
  for (std::size_t pos = 0; pos < bytes.size(); ++pos) {
    if (pos > 0 && bytes[pos - 1] != '\n') continue;
    if (!std::isalpha(bytes[pos])) continue;
    const std::string_view line = line_at(bytes, pos);
    const std::vector<std::string> words = split_words(line);
    if (words.size() != 3) continue;
    const std::string keyword = lower(words[0]);
    if (std::find(std::begin(kCellBlocks), std::end(kCellBlocks), keyword) == std::end(kCellBlocks)) continue;
    std::uint64_t count = 0, size = 0;
    if (std::from_chars(words[1].data(), words[1].data() + words[1].size(), count).ec != std::errc{} ||
        std::from_chars(words[2].data(), words[2].data() + words[2].size(), size).ec != std::errc{})
      continue;
    const std::string what = words[0] + " " + words[1] + " " + words[2];
    const std::uint64_t available = bytes.size() - std::min<std::uint64_t>(bytes.size(), pos + line.size() + 1);
    auto fail = [&](const std::string& problem) { throw IoError(path, "the block \"" + what + "\" " + problem, pos); };
    LegacyIntegers values(bytes, pos, binary, 4);
    values.skip_line();
    if (!offsets_layout) {
      // count cells, each "n i1 ... in", size values in all (int32 when binary).
      if (size > available / (binary ? 4 : 2) + 1) fail("declares more values than the file holds");
      std::uint64_t used = 0;
      for (std::uint64_t c = 0; c < count; ++c) {
        const auto n = values.next();
        if (!n) fail("ends after " + std::to_string(c) + " of its cells");
        if (*n < 0 || static_cast<std::uint64_t>(*n) >= size - std::min(used, size))
          fail("has cell " + std::to_string(c) + " with " + std::to_string(*n) + " points, more than the block holds");
        used += 1 + static_cast<std::uint64_t>(*n);
        for (std::int64_t k = 0; k < *n; ++k)
          if (!values.next()) fail("ends inside cell " + std::to_string(c));
      }
      if (used != size) fail("holds " + std::to_string(used) + " values in its cells, not " + std::to_string(size));
      pos = values.offset() - 1;
      continue;
    }
    // Version 5: "CELLS <offsets> <connectivity>", then OFFSETS <type> and CONNECTIVITY <type> blocks.
    auto typed_block = [&](const char* name, std::size_t at) {
      const std::vector<std::string> w = split_words(line_at(bytes, at));
      if (w.size() != 2 || lower(w[0]) != name) fail(std::string("is not followed by a ") + name + " line");
      const std::uint64_t width = legacy_type_size(lower(w[1]));
      if (width != 4 && width != 8)
        fail(std::string("has ") + name + " of type " + w[1] + " (expected vtktypeint32 or vtktypeint64)");
      LegacyIntegers block(bytes, at, binary, static_cast<std::size_t>(width));
      block.skip_line();
      return block;
    };
    LegacyIntegers offsets = typed_block("offsets", values.offset());
    if (count > available / (binary ? 4 : 2) + 1 || size > available / (binary ? 4 : 2) + 1)
      fail("declares more values than the file holds");
    std::int64_t previous = 0;
    for (std::uint64_t k = 0; k < count; ++k) {
      const auto o = offsets.next();
      if (!o) fail("ends after " + std::to_string(k) + " offsets");
      if ((k == 0 && *o != 0) || *o < previous || static_cast<std::uint64_t>(*o) > size)
        fail("has offset " + std::to_string(*o) + " at " + std::to_string(k) +
             " (offsets must start at 0, never decrease and stay within " + std::to_string(size) + ")");
      previous = *o;
    }
    if (count > 0 && static_cast<std::uint64_t>(previous) != size)
      fail("has a last offset of " + std::to_string(previous) + ", not " + std::to_string(size));
    offsets.skip_line();  // ASCII: the rest of the line; binary: the newline after the block
    LegacyIntegers connectivity = typed_block("connectivity", offsets.offset());
    for (std::uint64_t k = 0; k < size; ++k)
      if (!connectivity.next()) fail("ends after " + std::to_string(k) + " connectivity values");
    pos = connectivity.offset() - 1;
  }
}

/// Checks the magic, the ASCII/BINARY line and the DATASET line; checks that the point block the
/// header declares fits into the file (so VTK never allocates for points that are not there).
LegacyHeader parse_legacy_header(const fs::path& path, std::uintmax_t file_size) {
  const std::string head = read_head(path, 4096);
  if (!std::string_view(head).starts_with(kLegacyMagic))
    throw IoError(path, "not a legacy VTK file: it does not start with \"# vtk DataFile\"", 0);

  // "# vtk DataFile Version <major>.<minor>" and nothing else: VTK 9.1 reads its version with
  // sscanf and crashed (null read in vtkDataReader::ReadString) on a garbled line such as
  // "# vtk DataFile Version 5.LINES 1".
  {
    const std::string_view first = std::string_view(head).substr(0, head.find('\n'));
    const std::string_view prefix = "# vtk DataFile Version ";
    std::string_view rest = first.starts_with(prefix) ? first.substr(prefix.size()) : std::string_view{};
    while (!rest.empty() && (rest.back() == '\r' || rest.back() == ' ')) rest.remove_suffix(1);
    const std::size_t dot = rest.find('.');
    auto digits = [](std::string_view d) {
      return !d.empty() && d.size() <= 3 && std::all_of(d.begin(), d.end(), [](char c) { return c >= '0' && c <= '9'; });
    };
    if (dot == std::string_view::npos || !digits(rest.substr(0, dot)) || !digits(rest.substr(dot + 1)))
      throw IoError::at_line(path, "the first line must be \"# vtk DataFile Version <major>.<minor>\", found \"" +
                                       trim(first.substr(0, 80)) + "\"", 1);
  }
  LegacyHeader header;
  std::size_t pos = 0;
  std::size_t line_number = 0;
  bool saw_dataset = false;
  while (pos < head.size()) {
    const std::size_t eol = head.find('\n', pos);
    if (eol == std::string::npos) break;  // the rest of the head is an incomplete line
    const std::string_view line(head.data() + pos, eol - pos);
    const std::size_t line_start = pos;
    pos = eol + 1;
    ++line_number;
    if (line_number <= 2) continue;  // magic and title
    if (line_number == 3) {
      const std::string mode = lower(trim(line));
      if (mode.starts_with("binary")) {
        header.binary = true;
      } else if (!mode.starts_with("ascii")) {
        throw IoError::at_line(path, "the third line must be ASCII or BINARY, found \"" + trim(line) + "\"", 3);
      }
      continue;
    }
    if (!is_text_line(line)) break;
    const std::vector<std::string> words = split_words(line);
    if (words.empty()) continue;
    const std::string keyword = lower(words[0]);
    if (!saw_dataset) {
      if (keyword != "dataset" || words.size() < 2)
        throw IoError::at_line(path, "expected \"DATASET <type>\", found \"" + trim(line) + "\"", line_number);
      header.dataset = words[1];
      for (char& c : header.dataset) c = static_cast<char>(std::toupper(static_cast<unsigned char>(c)));
      saw_dataset = true;
      continue;
    }
    if (keyword != "points") continue;
    std::uint64_t count = 0;
    if (words.size() < 3 ||
        std::from_chars(words[1].data(), words[1].data() + words[1].size(), count).ec != std::errc{})
      throw IoError::at_line(path, "malformed POINTS line \"" + trim(line) + "\"", line_number);
    header.points = count;
    const std::uint64_t available = file_size - std::min<std::uint64_t>(file_size, pos);
    const std::uint64_t type_size = legacy_type_size(lower(words[2]));
    // Binary: 3 values of type_size bytes per point. ASCII: at least "0 " per value.
    const std::uint64_t per_value = header.binary ? type_size : 2;
    if (per_value > 0 && count > 0) {
      if (count > std::numeric_limits<std::uint64_t>::max() / (3 * per_value))
        throw IoError::at_line(path, "implausible point count " + words[1], line_number);
      const std::uint64_t needed = 3 * per_value * count - (header.binary ? 0 : 1);
      if (needed > available)
        throw IoError(path, "file is truncated: POINTS declares " + std::to_string(count) + " points (" +
                                std::to_string(needed) + " bytes) but only " + std::to_string(available) +
                                " bytes follow",
                      line_start);
    }
    break;
  }
  if (!saw_dataset) throw IoError(path, "the header ends before its DATASET line");
  check_legacy_tail(path, file_size);
  return header;
}

// ---------------------------------------------------------------------------------------------
// XML header

/// The value of attribute `name` in an XML start tag, or empty.
std::string xml_attribute(std::string_view tag, std::string_view name) {
  std::size_t pos = 0;
  while ((pos = tag.find(name, pos)) != std::string_view::npos) {
    const bool starts_word = pos > 0 && std::isspace(static_cast<unsigned char>(tag[pos - 1]));
    std::size_t i = pos + name.size();
    pos = i;
    if (!starts_word) continue;
    while (i < tag.size() && std::isspace(static_cast<unsigned char>(tag[i]))) ++i;
    if (i >= tag.size() || tag[i] != '=') continue;
    ++i;
    while (i < tag.size() && std::isspace(static_cast<unsigned char>(tag[i]))) ++i;
    if (i >= tag.size() || (tag[i] != '"' && tag[i] != '\'')) continue;
    const char quote = tag[i];
    const std::size_t end = tag.find(quote, i + 1);
    if (end == std::string_view::npos) return {};
    return std::string(tag.substr(i + 1, end - i - 1));
  }
  return {};
}

/// The `type` of the `<VTKFile ...>` element in `head`, or empty if there is none.
std::string xml_vtk_type(std::string_view head) {
  const std::size_t start = head.find("<VTKFile");
  if (start == std::string_view::npos) return {};
  const std::size_t end = head.find('>', start);
  const std::string_view tag = head.substr(start, end == std::string_view::npos ? head.size() - start : end - start);
  return xml_attribute(tag, "type");
}

bool looks_like_xml(std::string_view head) {
  if (head.starts_with("\xEF\xBB\xBF")) head.remove_prefix(3);
  while (!head.empty() && std::isspace(static_cast<unsigned char>(head.front()))) head.remove_prefix(1);
  return head.starts_with("<?xml") || head.starts_with("<VTKFile");
}

// VTK's XML readers allocate from sizes in the file before reading the data those sizes describe:
// the Piece element's counts, and the header in front of every binary array (compressed: block
// count, block size, size of the last block; uncompressed: the byte count). A 16 KB file can claim
// terabytes that way. These are checked here against what a file of its size can hold.

/// The start tags named `name` (e.g. "<DataArray") in `xml`, each as the text up to its '>'.
std::vector<std::string_view> xml_start_tags(std::string_view xml, std::string_view name) {
  std::vector<std::string_view> tags;
  std::size_t pos = 0;
  while ((pos = xml.find(name, pos)) != std::string_view::npos) {
    const std::size_t end = xml.find('>', pos);
    if (end == std::string_view::npos) break;
    tags.push_back(xml.substr(pos, end - pos));
    pos = end;
  }
  return tags;
}

/// Decodes the base64 text at the start of `text` (whitespace skipped) into up to `count` bytes.
std::vector<std::uint8_t> decode_base64_prefix(std::string_view text, std::size_t count) {
  auto value = [](char c) -> int {
    if (c >= 'A' && c <= 'Z') return c - 'A';
    if (c >= 'a' && c <= 'z') return c - 'a' + 26;
    if (c >= '0' && c <= '9') return c - '0' + 52;
    if (c == '+') return 62;
    if (c == '/') return 63;
    return -1;
  };
  std::vector<std::uint8_t> out;
  std::uint32_t bits = 0;
  int held = 0;
  for (char c : text) {
    if (out.size() >= count || c == '<' || c == '=') break;
    const int v = value(c);
    if (v < 0) continue;  // whitespace
    bits = (bits << 6) | static_cast<std::uint32_t>(v);
    held += 6;
    if (held >= 8) {
      held -= 8;
      out.push_back(static_cast<std::uint8_t>((bits >> held) & 0xffu));
    }
  }
  return out;
}

/// Word k of a binary header of `word_size`-byte unsigned integers.
std::uint64_t header_word(const std::vector<std::uint8_t>& header, int k, int word_size, bool big_endian) {
  std::uint64_t v = 0;
  for (int b = 0; b < word_size; ++b) {
    const std::uint8_t byte = header[static_cast<std::size_t>(k * word_size + (big_endian ? b : word_size - 1 - b))];
    v = (v << 8) | byte;
  }
  return v;
}

/// Throws IoError if a count or a binary array header of the XML file claims more data than
/// `bytes` (the whole file) can hold, before VTK allocates for it.
void check_xml_sizes(const fs::path& path, std::string_view bytes) {
  const double file_size = static_cast<double>(bytes.size());
  // zlib cannot expand data by more than about 1032:1; the slack covers tiny files.
  const double most_data = 1032.0 * file_size + 1048576.0;
  const std::size_t appended_tag = bytes.find("<AppendedData");
  const std::string_view xml = bytes.substr(0, appended_tag);  // binary data may follow
  const auto vtkfile = xml_start_tags(xml, "<VTKFile");
  if (vtkfile.empty()) return;
  const std::string header_type = xml_attribute(vtkfile.front(), "header_type");
  const int word_size = header_type == "UInt64" ? 8 : 4;
  if (!header_type.empty() && header_type != "UInt64" && header_type != "UInt32")
    throw IoError(path, "VTK XML header_type \"" + header_type + "\" is not supported (UInt32 or UInt64)");
  const bool compressed = !xml_attribute(vtkfile.front(), "compressor").empty();
  const bool big_endian = xml_attribute(vtkfile.front(), "byte_order") == "BigEndian";

  for (std::string_view piece : xml_start_tags(xml, "<Piece")) {
    for (const char* key : {"NumberOfPoints", "NumberOfCells", "NumberOfVerts", "NumberOfLines", "NumberOfStrips",
                            "NumberOfPolys"}) {
      const std::string text = xml_attribute(piece, key);
      double count = 0;
      if (text.empty() || std::from_chars(text.data(), text.data() + text.size(), count).ec != std::errc()) continue;
      if (count * 4 > most_data)
        throw IoError(path, std::string("the Piece declares ") + key + "=\"" + text + "\", more than a file of " +
                                std::to_string(bytes.size()) + " bytes can hold");
    }
  }

  std::size_t appended_start = std::string_view::npos;
  bool appended_base64 = false;
  if (appended_tag != std::string_view::npos) {
    const std::size_t tag_end = bytes.find('>', appended_tag);
    const std::size_t underscore = tag_end == std::string_view::npos ? tag_end : bytes.find('_', tag_end);
    if (underscore != std::string_view::npos) appended_start = underscore + 1;
    appended_base64 =
        tag_end != std::string_view::npos &&
        xml_attribute(bytes.substr(appended_tag, tag_end - appended_tag), "encoding") != "raw";
  }
  const int words = compressed ? 3 : 1;
  const auto header_bytes = static_cast<std::size_t>(words * word_size);
  for (std::string_view array : xml_start_tags(xml, "<DataArray")) {
    const std::string format = xml_attribute(array, "format");
    std::vector<std::uint8_t> header;
    if (format == "binary") {
      const std::size_t content = static_cast<std::size_t>(array.data() - bytes.data()) + array.size() + 1;
      if (content >= bytes.size()) continue;
      header = decode_base64_prefix(bytes.substr(content), header_bytes);
    } else if (format == "appended" && appended_start != std::string_view::npos) {
      const std::string offset_text = xml_attribute(array, "offset");
      std::uint64_t offset = 0;
      if (std::from_chars(offset_text.data(), offset_text.data() + offset_text.size(), offset).ec != std::errc()) continue;
      if (offset >= bytes.size() - appended_start)
        throw IoError(path, "a DataArray's appended data offset " + offset_text + " lies beyond the end of the file");
      const std::string_view data = bytes.substr(appended_start + static_cast<std::size_t>(offset));
      if (appended_base64) {
        header = decode_base64_prefix(data, header_bytes);
      } else {
        const std::size_t n = std::min(header_bytes, data.size());
        header.assign(data.begin(), data.begin() + static_cast<std::ptrdiff_t>(n));
      }
    } else {
      continue;
    }
    const std::string name = xml_attribute(array, "Name");
    const std::string what = "the binary header of DataArray \"" + name + "\"";
    if (header.size() < header_bytes) throw IoError(path, what + " is cut short (the file is truncated or malformed)");
    if (compressed) {
      const double blocks = static_cast<double>(header_word(header, 0, word_size, big_endian));
      const double block_size = static_cast<double>(header_word(header, 1, word_size, big_endian));
      if (blocks * word_size > file_size || blocks * block_size > most_data || block_size > most_data)
        throw IoError(path, what + " claims " + std::to_string(header_word(header, 0, word_size, big_endian)) +
                                " compressed blocks of " + std::to_string(header_word(header, 1, word_size, big_endian)) +
                                " bytes, more than a file of " + std::to_string(bytes.size()) + " bytes can hold");
    } else if (static_cast<double>(header_word(header, 0, word_size, big_endian)) > file_size) {
      throw IoError(path, what + " claims " + std::to_string(header_word(header, 0, word_size, big_endian)) +
                              " bytes of data, more than the file's " + std::to_string(bytes.size()));
    }
  }
}

/// Checks that the file is a VTK XML file of a supported type that ends with its closing tag
/// (VTK stops parsing at appended data, so it would not notice a cut there); returns the type.
std::string parse_xml_header(const fs::path& path, std::uintmax_t file_size) {
  const std::string head = read_head(path, 4096);
  if (!looks_like_xml(head)) throw IoError(path, "not a VTK XML file: it does not start with \"<?xml\" or \"<VTKFile\"", 0);
  const std::string type = xml_vtk_type(head);
  if (type.empty()) throw IoError(path, "not a VTK XML file: no <VTKFile type=\"...\"> element at the start");
  if (type != "UnstructuredGrid" && type != "PolyData")
    throw IoError(path, "VTK XML type \"" + type + "\" is not supported (expected UnstructuredGrid or PolyData)");
  const std::string tail = trim(read_tail(path, file_size, 256));
  if (!std::string_view(tail).ends_with("</VTKFile>"))
    throw IoError(path, "file is truncated: it does not end with </VTKFile>");
  return type;
}

// ---------------------------------------------------------------------------------------------
// Running a reader

/// Runs `reader` on `path` inside a message capture; returns its output or throws.
template <class Reader>
auto run_reader(Reader* reader, const fs::path& path, std::string_view action) {
  MessageCapture capture;
  reader->SetFileName(vtk_file_name(path).c_str());
  try {
    reader->Update();
  } catch (const std::bad_alloc&) {
    throw IoError(path, "not enough memory to read the file (does its header declare a huge count?)");
  } catch (const std::exception& e) {
    throw IoError(path, std::string(action) + " failed: " + e.what());
  }
  capture.throw_if_failed(path, action);
  auto* output = reader->GetOutput();
  if (output == nullptr) throw IoError(path, std::string(action) + " produced no data");
  return output;
}

/// Reads a legacy file as a point set; checks the point count against the header.
vtkSmartPointer<vtkPointSet> read_legacy(const fs::path& path) {
  const std::uintmax_t size = require_regular_file(path);
  const LegacyHeader header = parse_legacy_header(path, size);
  check_legacy_cells(path, read_file_bytes(path), header.binary);
  vtkSmartPointer<vtkPointSet> data;
  auto configure = [](vtkDataReader* reader) {
    reader->ReadAllScalarsOn();
    reader->ReadAllVectorsOn();
    reader->ReadAllNormalsOn();
    reader->ReadAllTensorsOn();
    reader->ReadAllColorScalarsOn();
    reader->ReadAllTCoordsOn();
    reader->ReadAllFieldsOn();
  };
  if (header.dataset == "UNSTRUCTURED_GRID") {
    vtkNew<vtkUnstructuredGridReader> reader;
    configure(reader);
    data = run_reader(reader.Get(), path, "VTK's legacy reader");
  } else if (header.dataset == "POLYDATA") {
    vtkNew<vtkPolyDataReader> reader;
    configure(reader);
    data = run_reader(reader.Get(), path, "VTK's legacy reader");
  } else {
    throw IoError(path, "legacy VTK dataset type " + header.dataset +
                            " is not supported (expected UNSTRUCTURED_GRID or POLYDATA)");
  }
  const vtkIdType n = data->GetNumberOfPoints();
  if (header.points && static_cast<std::uint64_t>(n) != *header.points)
    throw IoError(path, "VTK read " + std::to_string(n) + " points but the header declares " +
                            std::to_string(*header.points) + " (the file may be truncated or corrupt)");
  return data;
}

/// Reads an XML .vtu/.vtp file as a point set.
vtkSmartPointer<vtkPointSet> read_xml(const fs::path& path) {
  const std::uintmax_t size = require_regular_file(path);
  const std::string type = parse_xml_header(path, size);
  {
    const std::vector<std::uint8_t> bytes = read_file_bytes(path);
    check_xml_sizes(path, std::string_view(reinterpret_cast<const char*>(bytes.data()), bytes.size()));
  }
  if (type == "UnstructuredGrid") {
    vtkNew<vtkXMLUnstructuredGridReader> reader;
    return run_reader(reader.Get(), path, "VTK's XML reader");
  }
  vtkNew<vtkXMLPolyDataReader> reader;
  return run_reader(reader.Get(), path, "VTK's XML reader");
}

/// Legacy or XML by the file's first bytes.
vtkSmartPointer<vtkPointSet> read_any(const fs::path& path) {
  require_regular_file(path);
  const std::string head = read_head(path, 64);
  if (std::string_view(head).starts_with(kLegacyMagic)) return read_legacy(path);
  if (looks_like_xml(head)) return read_xml(path);
  throw IoError(path, "not a VTK file: it starts neither with \"# vtk DataFile\" nor with XML", 0);
}

// ---------------------------------------------------------------------------------------------
// Array conversion

bool is_floating_type(int vtk_type) { return vtk_type == VTK_FLOAT || vtk_type == VTK_DOUBLE; }

/// Calls `sink(k, value)` for every value k (tuple-major) of an array whose element type is `T`;
/// reads the storage directly where it is a plain array, else goes through `generic`.
template <class T, class Sink, class Generic>
void for_each_typed(vtkDataArray* array, Sink& sink, Generic& generic) {
  auto* aos = vtkAOSDataArrayTemplate<T>::FastDownCast(array);
  if (aos == nullptr) {
    generic();
    return;
  }
  const vtkIdType count = aos->GetNumberOfValues();
  const T* values = aos->GetPointer(0);
  for (vtkIdType k = 0; k < count; ++k) sink(k, values[k]);
}

/// Calls `sink(k, value)` for every value k of `array` (tuple-major), with `value` of the array's
/// own element type where the storage allows, else as double.
template <class Sink>
void for_each_value(vtkDataArray* array, Sink&& sink) {
  auto generic = [&] {
    const vtkIdType count = array->GetNumberOfValues();
    const int components = array->GetNumberOfComponents();
    for (vtkIdType k = 0; k < count; ++k)
      sink(k, array->GetComponent(k / components, static_cast<int>(k % components)));
  };
  switch (array->GetDataType()) {
    vtkTemplateMacro(for_each_typed<VTK_TT>(array, sink, generic));
    default:
      generic();
  }
}

std::string array_label(vtkAbstractArray* array, int index) {
  const char* name = array->GetName();
  return name != nullptr && *name != '\0' ? std::string(name) : "unnamed_" + std::to_string(index);
}

/// A value as short text: integers exactly, floating values in their shortest round-trip form.
template <class T>
std::string number_text(T v) {
  if constexpr (std::is_integral_v<T>) {
    return std::to_string(static_cast<std::conditional_t<std::is_signed_v<T>, long long, unsigned long long>>(v));
  } else {
    char buffer[64];
    const auto result = std::to_chars(buffer, buffer + sizeof buffer, static_cast<double>(v));
    return std::string(buffer, result.ptr);
  }
}

/// Converts one numeric point array into an Attribute.
Attribute to_attribute(vtkDataArray* array, const std::string& name, const fs::path& path) {
  Attribute out;
  out.name = name;
  out.components = array->GetNumberOfComponents();
  const auto count = static_cast<std::size_t>(array->GetNumberOfValues());
  if (is_floating_type(array->GetDataType())) {
    out.type = ScalarType::Float32;
    out.floats.resize(count);
    for_each_value(array, [&](vtkIdType k, auto v) { out.floats[static_cast<std::size_t>(k)] = static_cast<float>(v); });
    return out;
  }
  out.type = ScalarType::Int32;
  out.ints.resize(count);
  for_each_value(array, [&](vtkIdType k, auto v) {
    using T = decltype(v);
    bool fits;
    if constexpr (std::is_integral_v<T> && sizeof(T) < 4) {
      fits = true;  // char, short and their unsigned forms
    } else if constexpr (std::is_integral_v<T>) {
      fits = std::in_range<std::int32_t>(v);
    } else {
      fits = v >= -2147483648.0 && v <= 2147483647.0 && v == static_cast<double>(static_cast<std::int64_t>(v));
    }
    if (!fits) {
      const auto point = static_cast<std::size_t>(k) / static_cast<std::size_t>(out.components);
      throw IoError(path, "point array \"" + name + "\" holds " + number_text(v) + " at point " +
                              std::to_string(point) + ", which does not fit a 32-bit signed integer");
    }
    out.ints[static_cast<std::size_t>(k)] = static_cast<std::int32_t>(v);
  });
  return out;
}

/// Every numeric point array with 1–4 components except `skip`; each must have `points` tuples.
std::vector<Attribute> point_attributes(vtkPointData* data, vtkIdType points, const fs::path& path,
                                        vtkAbstractArray* skip = nullptr) {
  std::vector<Attribute> out;
  if (data == nullptr) return out;
  for (int i = 0; i < data->GetNumberOfArrays(); ++i) {
    vtkAbstractArray* abstract = data->GetAbstractArray(i);
    if (abstract == nullptr || abstract == skip) continue;
    auto* array = vtkDataArray::SafeDownCast(abstract);
    if (array == nullptr) continue;  // strings and other non-numeric arrays
    const int components = array->GetNumberOfComponents();
    if (components < 1 || components > 4) continue;
    const std::string name = array_label(abstract, i);
    if (array->GetNumberOfTuples() != points)
      throw IoError(path, "point array \"" + name + "\" has " + std::to_string(array->GetNumberOfTuples()) +
                              " values but there are " + std::to_string(points) +
                              " points (the file may be truncated or corrupt)");
    out.push_back(to_attribute(array, name, path));
  }
  return out;
}

std::vector<Vec3f> positions_of(vtkPointSet* data, const fs::path& path) {
  const vtkIdType n = data->GetNumberOfPoints();
  std::vector<Vec3f> out(static_cast<std::size_t>(n));
  if (n == 0) return out;
  vtkPoints* points = data->GetPoints();
  vtkDataArray* array = points != nullptr ? points->GetData() : nullptr;
  if (array == nullptr || array->GetNumberOfComponents() != 3 || array->GetNumberOfTuples() != n)
    throw IoError(path, "the point coordinates are missing or malformed");
  for_each_value(array, [&](vtkIdType k, auto v) {
    out[static_cast<std::size_t>(k / 3)][static_cast<int>(k % 3)] = static_cast<float>(v);
  });
  return out;
}

ParticleSet to_particles(vtkPointSet* data, const fs::path& path) {
  const vtkIdType n = data->GetNumberOfPoints();
  if (n == 0) throw IoError(path, "contains no points");
  ParticleSet out;
  out.positions = positions_of(data, path);
  out.attributes = point_attributes(data->GetPointData(), n, path);
  return out;
}

// ---------------------------------------------------------------------------------------------
// Cells to triangles

class TriangleSink {
 public:
  TriangleSink(std::vector<std::array<std::uint32_t, 3>>& out, std::vector<std::array<std::uint32_t, 4>>& quads,
               vtkIdType points, const fs::path& path)
      : out_(out), quads_(quads), points_(points), path_(path) {}

  /// A polygon: 4 points give a quad (like surfrec's own readers), others are fanned.
  void fan(vtkIdType n, const vtkIdType* ids, vtkIdType cell) {
    check(n, ids, cell);
    if (n == 4) {
      quads_.push_back({static_cast<std::uint32_t>(ids[0]), static_cast<std::uint32_t>(ids[1]),
                        static_cast<std::uint32_t>(ids[2]), static_cast<std::uint32_t>(ids[3])});
      return;
    }
    for (vtkIdType j = 1; j + 1 < n; ++j) add(ids[0], ids[j], ids[j + 1]);
  }
  void strip(vtkIdType n, const vtkIdType* ids, vtkIdType cell) {
    check(n, ids, cell);
    for (vtkIdType j = 0; j + 2 < n; ++j) {
      if (j % 2 == 0) add(ids[j], ids[j + 1], ids[j + 2]);
      else add(ids[j + 1], ids[j], ids[j + 2]);
    }
  }

 private:
  void check(vtkIdType n, const vtkIdType* ids, vtkIdType cell) const {
    for (vtkIdType j = 0; j < n; ++j) {
      if (ids[j] < 0 || ids[j] >= points_)
        throw IoError(path_, "cell " + std::to_string(cell) + " refers to point " + std::to_string(ids[j]) +
                                 " but there are only " + std::to_string(points_) + " points");
    }
  }
  void add(vtkIdType a, vtkIdType b, vtkIdType c) {
    out_.push_back({static_cast<std::uint32_t>(a), static_cast<std::uint32_t>(b), static_cast<std::uint32_t>(c)});
  }
  std::vector<std::array<std::uint32_t, 3>>& out_;
  std::vector<std::array<std::uint32_t, 4>>& quads_;
  vtkIdType points_;
  const fs::path& path_;
};

template <class F>
void for_each_cell(vtkCellArray* cells, F&& f) {
  if (cells == nullptr) return;
  auto it = vtkSmartPointer<vtkCellArrayIterator>::Take(cells->NewIterator());
  vtkIdType cell = 0;
  for (it->GoToFirstCell(); !it->IsDoneWithTraversal(); it->GoToNextCell(), ++cell) {
    vtkIdType n = 0;
    const vtkIdType* ids = nullptr;
    it->GetCurrentCell(n, ids);
    f(n, ids, cell);
  }
}

/// Fills mesh.triangles and mesh.quads from the cells of `data`.
void cells_of(vtkPointSet* data, const fs::path& path, TriangleMesh& mesh) {
  const vtkIdType points = data->GetNumberOfPoints();
  if (points > static_cast<vtkIdType>(std::numeric_limits<std::uint32_t>::max()))
    throw IoError(path, "has more points than a mesh can index with 32 bits");
  TriangleSink sink(mesh.triangles, mesh.quads, points, path);
  if (auto* poly = vtkPolyData::SafeDownCast(data)) {
    for_each_cell(poly->GetPolys(), [&](vtkIdType n, const vtkIdType* ids, vtkIdType c) { sink.fan(n, ids, c); });
    for_each_cell(poly->GetStrips(), [&](vtkIdType n, const vtkIdType* ids, vtkIdType c) { sink.strip(n, ids, c); });
    return;
  }
  auto* grid = vtkUnstructuredGrid::SafeDownCast(data);
  if (grid == nullptr) throw IoError(path, std::string("dataset type ") + data->GetClassName() + " holds no surface");
  vtkCellArray* cells = grid->GetCells();
  std::size_t volume_cells = 0;
  for_each_cell(cells, [&](vtkIdType n, const vtkIdType* ids, vtkIdType c) {
    switch (grid->GetCellType(c)) {
      case VTK_TRIANGLE:
      case VTK_QUAD:
      case VTK_POLYGON: sink.fan(n, ids, c); break;
      case VTK_TRIANGLE_STRIP: sink.strip(n, ids, c); break;
      case VTK_EMPTY_CELL:
      case VTK_VERTEX:
      case VTK_POLY_VERTEX:
      case VTK_LINE:
      case VTK_POLY_LINE: break;
      default: ++volume_cells;
    }
  });
  if (volume_cells > 0)
    throw IoError(path, "holds " + std::to_string(volume_cells) +
                            " cells that are neither surface polygons, lines nor vertices; only surface meshes are supported");
}

/// The point normals: the active normals, else a 3-component floating array called "Normals".
vtkDataArray* normals_of(vtkPointData* data) {
  if (data == nullptr) return nullptr;
  vtkDataArray* normals = data->GetNormals();
  if (normals == nullptr) normals = data->GetArray("Normals");
  if (normals == nullptr || normals->GetNumberOfComponents() != 3 || !is_floating_type(normals->GetDataType()))
    return nullptr;
  return normals;
}

TriangleMesh to_mesh(vtkPointSet* data, const fs::path& path) {
  TriangleMesh mesh;
  const vtkIdType n = data->GetNumberOfPoints();
  mesh.vertices = positions_of(data, path);
  cells_of(data, path, mesh);
  vtkPointData* point_data = data->GetPointData();
  vtkDataArray* normals = normals_of(point_data);
  if (normals != nullptr) {
    if (normals->GetNumberOfTuples() != n)
      throw IoError(path, "the normals array has " + std::to_string(normals->GetNumberOfTuples()) +
                              " values but there are " + std::to_string(n) + " points");
    mesh.normals.resize(static_cast<std::size_t>(n));
    for_each_value(normals, [&](vtkIdType k, auto v) {
      mesh.normals[static_cast<std::size_t>(k / 3)][static_cast<int>(k % 3)] = static_cast<float>(v);
    });
  }
  mesh.attributes = point_attributes(point_data, n, path, normals);
  return mesh;
}

// ---------------------------------------------------------------------------------------------
// Writing .vtp

vtkSmartPointer<vtkFloatArray> float_array(const char* name, int components, std::size_t tuples) {
  auto array = vtkSmartPointer<vtkFloatArray>::New();
  array->SetName(name);
  array->SetNumberOfComponents(components);
  array->SetNumberOfTuples(static_cast<vtkIdType>(tuples));
  return array;
}

vtkSmartPointer<vtkFloatArray> vec3_array(const char* name, const std::vector<Vec3f>& values) {
  auto array = float_array(name, 3, values.size());
  float* out = array->GetPointer(0);
  for (std::size_t i = 0; i < values.size(); ++i) {
    out[3 * i] = values[i].x;
    out[3 * i + 1] = values[i].y;
    out[3 * i + 2] = values[i].z;
  }
  return array;
}

/// The triangles, then the quads, as the polygons of `cells`.
template <class Array, class Index>
void fill_cells(const TriangleMesh& mesh, vtkCellArray* cells) {
  vtkNew<Array> offsets;
  vtkNew<Array> connectivity;
  const std::size_t t = mesh.triangles.size(), q = mesh.quads.size();
  offsets->SetNumberOfValues(static_cast<vtkIdType>(t + q + 1));
  connectivity->SetNumberOfValues(static_cast<vtkIdType>(3 * t + 4 * q));
  vtkIdType cell = 0, at = 0;
  offsets->SetValue(0, 0);
  auto add = [&](const auto& list) {
    for (const auto& c : list) {
      for (std::uint32_t v : c) connectivity->SetValue(at++, static_cast<Index>(v));
      offsets->SetValue(++cell, static_cast<Index>(at));
    }
  };
  add(mesh.triangles);
  add(mesh.quads);
  cells->SetData(offsets, connectivity);
}

vtkSmartPointer<vtkPolyData> to_polydata(const TriangleMesh& mesh) {
  auto poly = vtkSmartPointer<vtkPolyData>::New();
  vtkNew<vtkPoints> points;
  points->SetData(vec3_array("Points", mesh.vertices));
  poly->SetPoints(points);

  vtkNew<vtkCellArray> cells;
  const std::size_t ids = 3 * mesh.triangles.size() + 4 * mesh.quads.size();
  if (ids <= static_cast<std::size_t>(std::numeric_limits<std::int32_t>::max())) {
    fill_cells<vtkTypeInt32Array, std::int32_t>(mesh, cells);
  } else {
    fill_cells<vtkTypeInt64Array, std::int64_t>(mesh, cells);
  }
  poly->SetPolys(cells);

  vtkPointData* point_data = poly->GetPointData();
  if (!mesh.normals.empty()) point_data->SetNormals(vec3_array("Normals", mesh.normals));
  for (const Attribute& a : mesh.attributes) {
    const std::size_t tuples = mesh.vertices.size();
    if (a.type == ScalarType::Float32) {
      auto array = float_array(a.name.c_str(), a.components, tuples);
      std::copy(a.floats.begin(), a.floats.end(), array->GetPointer(0));
      point_data->AddArray(array);
    } else {
      vtkNew<vtkIntArray> array;
      array->SetName(a.name.c_str());
      array->SetNumberOfComponents(a.components);
      array->SetNumberOfTuples(static_cast<vtkIdType>(tuples));
      std::copy(a.ints.begin(), a.ints.end(), array->GetPointer(0));
      point_data->AddArray(array);
    }
  }
  return poly;
}

// ---------------------------------------------------------------------------------------------
// The formats

bool sniff_legacy(std::string_view head) { return head.starts_with(kLegacyMagic); }

bool sniff_xml(std::string_view head) {
  if (!looks_like_xml(head)) return false;
  const std::string type = xml_vtk_type(head);
  return type == "UnstructuredGrid" || type == "PolyData";
}

class LegacyVtkParticleFormat final : public ParticleFormat {
 public:
  std::string name() const override { return "vtk"; }
  std::vector<std::string> extensions() const override { return {".vtk"}; }
  bool sniff(std::string_view head) const override { return sniff_legacy(head); }
  ParticleSet read(const fs::path& path) const override { return to_particles(read_legacy(path), path); }
};

class XmlVtkParticleFormat final : public ParticleFormat {
 public:
  std::string name() const override { return "vtk_xml"; }
  std::vector<std::string> extensions() const override { return {".vtu", ".vtp"}; }
  bool sniff(std::string_view head) const override { return sniff_xml(head); }
  ParticleSet read(const fs::path& path) const override { return to_particles(read_xml(path), path); }
};

class VtkMeshReaderFormat final : public MeshFormat {
 public:
  std::string name() const override { return "vtk_mesh"; }
  std::vector<std::string> extensions() const override { return {".vtk", ".vtp"}; }
  bool can_read() const override { return true; }
  bool can_write() const override { return false; }
  TriangleMesh read(const fs::path& path) const override { return to_mesh(read_any(path), path); }
  void write(const TriangleMesh&, const fs::path& path, const MeshWriteOptions&) const override {
    throw IoError(path, "the vtk_mesh format only reads; .vtp files are written by the vtp format");
  }
};

class VtpMeshWriterFormat final : public MeshFormat {
 public:
  std::string name() const override { return "vtp"; }
  std::vector<std::string> extensions() const override { return {".vtp"}; }
  bool can_read() const override { return false; }
  bool can_write() const override { return true; }
  TriangleMesh read(const fs::path& path) const override {
    throw IoError(path, "the vtp format only writes; .vtp files are read by the vtk_mesh format");
  }
  void write(const TriangleMesh& mesh, const fs::path& path, const MeshWriteOptions& options) const override {
    check_mesh_for_writing(mesh, path);
    std::error_code ec;
    if (fs::is_directory(path, ec)) throw IoError(path, "is a directory, not a file");
    MessageCapture capture;
    vtkSmartPointer<vtkPolyData> poly = to_polydata(mesh);
    vtkNew<vtkXMLPolyDataWriter> writer;
    writer->SetFileName(vtk_file_name(path).c_str());
    writer->SetInputData(poly);
    writer->SetHeaderTypeToUInt64();
    if (options.binary) {
      writer->SetDataModeToAppended();
      writer->EncodeAppendedDataOff();
      writer->SetCompressorTypeToZLib();
    } else {
      writer->SetDataModeToAscii();
      writer->SetCompressorTypeToNone();
    }
    int ok = 0;
    try {
      ok = writer->Write();
    } catch (const std::bad_alloc&) {
      throw IoError(path, "not enough memory to write the mesh");
    }
    capture.throw_if_failed(path, "VTK's XML writer");
    if (ok != 1) throw IoError(path, "VTK's XML writer failed (is the disk full or the folder read-only?)");
  }
};

template <class Registry>
bool has_name(const Registry& registry, const std::string& name) {
  const std::vector<std::string> names = registry.names();
  return std::find(names.begin(), names.end(), name) != names.end();
}

}  // namespace

void register_vtk_formats(ParticleFormatRegistry& particles, MeshFormatRegistry& meshes) {
  quiet_vtk();
  if (particles.find("vtk") == nullptr) particles.add(std::make_unique<LegacyVtkParticleFormat>());
  if (particles.find("vtk_xml") == nullptr) particles.add(std::make_unique<XmlVtkParticleFormat>());
  if (!has_name(meshes, "vtk_mesh")) meshes.add(std::make_unique<VtkMeshReaderFormat>());
  if (!has_name(meshes, "vtp")) meshes.add(std::make_unique<VtpMeshWriterFormat>());
}

namespace detail {

namespace {

template <class Reader>
ReferenceMesh reference_read(const fs::path& path) {
  vtkNew<Reader> reader;
  vtkPolyData* poly = run_reader(reader.Get(), path, "VTK's reference reader");
  ReferenceMesh out;
  const vtkIdType n = poly->GetNumberOfPoints();
  out.points = n > 0 ? positions_of(poly, path) : std::vector<Vec3f>{};
  for_each_cell(poly->GetPolys(), [&](vtkIdType count, const vtkIdType* ids, vtkIdType cell) {
    if (count != 3) {
      ++out.other_cells;
      return;
    }
    for (int j = 0; j < 3; ++j) {
      if (ids[j] < 0 || ids[j] >= n)
        throw IoError(path, "polygon " + std::to_string(cell) + " refers to point " + std::to_string(ids[j]) +
                                " of " + std::to_string(n));
    }
    out.triangles.push_back({static_cast<std::uint32_t>(ids[0]), static_cast<std::uint32_t>(ids[1]),
                             static_cast<std::uint32_t>(ids[2])});
  });
  out.other_cells += static_cast<std::size_t>(poly->GetNumberOfStrips() + poly->GetNumberOfLines() +
                                              poly->GetNumberOfVerts());
  vtkPointData* point_data = poly->GetPointData();
  out.has_normals = point_data->GetNormals() != nullptr;
  for (int i = 0; i < point_data->GetNumberOfArrays(); ++i)
    out.point_arrays.push_back(array_label(point_data->GetAbstractArray(i), i));
  return out;
}

}  // namespace

ReferenceMesh read_with_vtk_reference_reader(const fs::path& path) {
  require_regular_file(path);
  const std::string ext = extension_of(path);
  if (ext == ".vtk") return reference_read<vtkPolyDataReader>(path);
  if (ext == ".ply") return reference_read<vtkPLYReader>(path);
  if (ext == ".vtp") return reference_read<vtkXMLPolyDataReader>(path);
  throw IoError(path, "no VTK reference reader for extension \"" + ext + "\" (expected .vtk, .ply or .vtp)");
}

ParticleSet read_particles_with_vtk(const fs::path& path) { return to_particles(read_any(path), path); }

TriangleMesh read_mesh_with_vtk(const fs::path& path) { return to_mesh(read_any(path), path); }

}  // namespace detail
}  // namespace surfrec::io
