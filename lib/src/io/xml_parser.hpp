#pragma once
/// \file
/// \brief The small XML tokenizer behind the VTK XML reader (vtk_xml_format.cpp), and the message
/// helpers it shares with that reader. Private to the library.
///
/// It reads elements, attributes (with entities replaced), character data, comments, `<?...?>`,
/// CDATA and `<!DOCTYPE>`; nesting is limited to 64 levels. An `<AppendedData>` section is not
/// tokenized: everything from its `_` to the last `</AppendedData>` of the file is kept as bytes.

#include <algorithm>
#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <string>
#include <string_view>
#include <vector>

namespace surfrec::io::detail {

/// \brief True for the four XML whitespace characters: space, tab, newline, carriage return.
inline bool is_space(char c) {
  return c == ' ' || c == '\t' || c == '\n' || c == '\r';
}

/// \brief True if `s` is empty or holds only XML whitespace.
inline bool all_space(std::string_view s) {
  return std::all_of(s.begin(), s.end(), is_space);
}

/// \brief `s` in double quotes for a message: at most 60 characters, control bytes shown as '?'.
std::string in_quotes(std::string_view s);

/// \brief Builds IoErrors naming the file, with a line number (XML) or a byte offset (binary data).
class Errors {
 public:
  /// \brief Messages about `text`, the whole file, read from `path` (both must outlive this).
  Errors(std::string_view text, const std::filesystem::path& path) : text_(text), path_(path) {}
  /// \brief Throws an IoError about the line that holds byte `offset`.
  [[noreturn]] void at_line(std::size_t offset, const std::string& problem) const;
  /// \brief Throws an IoError at byte `offset` of the file.
  [[noreturn]] void at_byte(std::size_t offset, const std::string& problem) const;
  /// \brief Throws an IoError naming only the file.
  [[noreturn]] void plain(const std::string& problem) const;
  /// \brief The 1-based line number of byte `offset` (the last line if it is past the end).
  std::uint64_t line_of(std::size_t offset) const;
  /// \brief The file the messages name.
  const std::filesystem::path& path() const { return path_; }

 private:
  std::string_view text_;
  const std::filesystem::path& path_;
};

/// \brief One attribute of a start tag.
struct XmlAttribute {
  std::string_view name;  ///< as in the file
  std::string value;      ///< entities replaced
};

/// \brief One element: its tag, where it starts, its children and its own text.
struct XmlElement {
  std::string_view name;                 ///< the tag name, as in the file
  std::size_t offset = 0;                ///< byte offset of its '<'
  std::vector<XmlAttribute> attributes;  ///< in file order, names unique
  std::vector<std::size_t> children;     ///< indices into XmlDocument::elements
  std::vector<std::string_view> text;    ///< its own character data, in pieces between child elements

  /// \brief The value of the attribute `key`, or nullptr if the tag has none.
  const std::string* attribute(std::string_view key) const;
};

/// \brief The bytes between "_" and "</AppendedData>".
struct AppendedSection {
  bool present = false;    ///< the file has an `<AppendedData>` element
  bool base64 = false;     ///< its encoding is "base64" (else "raw")
  std::size_t offset = 0;  ///< byte offset of the first byte after "_" in the file
  std::string_view bytes;  ///< everything up to the last "</AppendedData>" of the file
};

/// \brief A parsed file: all elements in document order and the appended data section.
struct XmlDocument {
  std::vector<XmlElement> elements;  ///< elements[0] is the root
  AppendedSection appended;          ///< `present` is false if the file has none

  /// \brief The first child of `parent` named `name`, or nullptr.
  const XmlElement* first_child(const XmlElement& parent, std::string_view name) const;
  /// \brief All children of `parent` named `name`, in file order.
  std::vector<const XmlElement*> children(const XmlElement& parent, std::string_view name) const;
};

/// \brief Parses the XML structure of a VTK file (`text`, a leading UTF-8 BOM skipped); the
/// appended data section is kept as bytes.
/// \throw IoError (through `err`) naming the line of the first syntax error, a second root
/// element, nesting deeper than 64, or an `<AppendedData>` without a valid encoding or end.
XmlDocument parse_xml(std::string_view text, const Errors& err);

}  // namespace surfrec::io::detail
