// The XML tokenizer of the VTK XML reader: elements, attributes, character data, and the
// <AppendedData> section kept as bytes (see xml_parser.hpp).
#include "xml_parser.hpp"

#include <algorithm>
#include <charconv>
#include <cstdint>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include "surfrec/core/error.hpp"

namespace surfrec::io::detail {

std::string in_quotes(std::string_view s) {
  std::string out = "\"";
  for (std::size_t i = 0; i < s.size() && i < 60; ++i) {
    const auto u = static_cast<unsigned char>(s[i]);
    out.push_back(u < 0x20 || u == 0x7f ? '?' : s[i]);
  }
  if (s.size() > 60) out += "...";
  return out + "\"";
}

void Errors::at_line(std::size_t offset, const std::string& problem) const {
  throw IoError::at_line(path_, problem, line_of(offset));
}

void Errors::at_byte(std::size_t offset, const std::string& problem) const {
  throw IoError(path_, problem, offset);
}

void Errors::plain(const std::string& problem) const {
  throw IoError(path_, problem);
}

std::uint64_t Errors::line_of(std::size_t offset) const {
  const std::size_t end = std::min(offset, text_.size());
  return 1 +
         static_cast<std::uint64_t>(std::count(text_.begin(), text_.begin() + static_cast<std::ptrdiff_t>(end), '\n'));
}

const std::string* XmlElement::attribute(std::string_view key) const {
  for (const XmlAttribute& a : attributes)
    if (a.name == key) return &a.value;
  return nullptr;
}

const XmlElement* XmlDocument::first_child(const XmlElement& parent, std::string_view name) const {
  for (const std::size_t k : parent.children)
    if (elements[k].name == name) return &elements[k];
  return nullptr;
}

std::vector<const XmlElement*> XmlDocument::children(const XmlElement& parent, std::string_view name) const {
  std::vector<const XmlElement*> out;
  for (const std::size_t k : parent.children)
    if (elements[k].name == name) out.push_back(&elements[k]);
  return out;
}

namespace {

constexpr std::size_t kMaxDepth = 64;  // XML nesting; VTK files use about 6

bool is_name_char(char c) {
  const auto u = static_cast<unsigned char>(c);
  return (u >= 'a' && u <= 'z') || (u >= 'A' && u <= 'Z') || (u >= '0' && u <= '9') || c == '_' || c == ':' ||
         c == '-' || c == '.' || u >= 0x80;
}

void append_utf8(std::string& out, std::uint32_t cp) {
  if (cp < 0x80) {
    out.push_back(static_cast<char>(cp));
  } else if (cp < 0x800) {
    out.push_back(static_cast<char>(0xC0 | (cp >> 6)));
    out.push_back(static_cast<char>(0x80 | (cp & 0x3F)));
  } else if (cp < 0x10000) {
    out.push_back(static_cast<char>(0xE0 | (cp >> 12)));
    out.push_back(static_cast<char>(0x80 | ((cp >> 6) & 0x3F)));
    out.push_back(static_cast<char>(0x80 | (cp & 0x3F)));
  } else {
    out.push_back(static_cast<char>(0xF0 | (cp >> 18)));
    out.push_back(static_cast<char>(0x80 | ((cp >> 12) & 0x3F)));
    out.push_back(static_cast<char>(0x80 | ((cp >> 6) & 0x3F)));
    out.push_back(static_cast<char>(0x80 | (cp & 0x3F)));
  }
}

/// An attribute value with &amp; &lt; &gt; &quot; &apos; and &#N; / &#xH; replaced.
std::string unescape(std::string_view raw, std::size_t offset, const Errors& err) {
  if (raw.find('&') == std::string_view::npos) return std::string(raw);
  std::string out;
  out.reserve(raw.size());
  for (std::size_t i = 0; i < raw.size(); ++i) {
    if (raw[i] != '&') {
      out.push_back(raw[i]);
      continue;
    }
    const std::size_t semi = raw.find(';', i);
    if (semi == std::string_view::npos || semi - i > 12)
      err.at_line(offset + i, "'&' in an attribute value does not start an entity such as &amp;");
    const std::string_view entity = raw.substr(i + 1, semi - i - 1);
    if (entity == "amp")
      out.push_back('&');
    else if (entity == "lt")
      out.push_back('<');
    else if (entity == "gt")
      out.push_back('>');
    else if (entity == "quot")
      out.push_back('"');
    else if (entity == "apos")
      out.push_back('\'');
    else {
      std::uint32_t cp = 0;
      bool ok = entity.size() >= 2 && entity[0] == '#';
      if (ok) {
        const bool hex = entity[1] == 'x';
        const std::string_view digits = entity.substr(hex ? 2 : 1);
        const auto [ptr, ec] = std::from_chars(digits.data(), digits.data() + digits.size(), cp, hex ? 16 : 10);
        ok = !digits.empty() && ec == std::errc{} && ptr == digits.data() + digits.size() && cp != 0 &&
             cp <= 0x10FFFF && (cp < 0xD800 || cp > 0xDFFF);
      }
      if (!ok)
        err.at_line(offset + i, "unknown entity &" + std::string(entity.substr(0, 12)) + "; in an attribute value");
      append_utf8(out, cp);
    }
    i = semi;
  }
  return out;
}

/// One pass over the file: each construct at `pos_` is consumed by one of the member functions.
class XmlParser {
 public:
  XmlParser(std::string_view text, const Errors& err)
      : text_(text), n_(text.size()), err_(err), pos_(text.starts_with("\xEF\xBB\xBF") ? 3 : 0) {}

  XmlDocument run() {
    while (pos_ < n_) {
      if (text_[pos_] != '<') {
        character_data();
        continue;
      }
      if (skip_markup()) continue;
      if (text_.substr(pos_).starts_with("</")) {
        end_tag();
        continue;
      }
      start_tag();
    }
    finish();
    return std::move(doc_);
  }

 private:
  static constexpr auto npos = std::string_view::npos;

  void skip_space(std::size_t& p) const {
    while (p < n_ && is_space(text_[p])) ++p;
  }

  std::string_view read_name(std::size_t& p, const std::string& what) const {
    const std::size_t start = p;
    while (p < n_ && is_name_char(text_[p])) ++p;
    if (p == start)
      err_.at_line(start, "expected " + what + ", found " +
                              (start < n_ ? in_quotes(text_.substr(start, 1)) : std::string("the end of the file")));
    return text_.substr(start, p - start);
  }

  std::string element_name(std::size_t k) const { return std::string(doc_.elements[k].name); }

  /// Text up to the next '<': kept by the open element, else only whitespace is allowed.
  void character_data() {
    const std::size_t lt = text_.find('<', pos_);
    const std::size_t end = lt == npos ? n_ : lt;
    const std::string_view piece = text_.substr(pos_, end - pos_);
    if (!open_.empty()) {
      doc_.elements[open_.back()].text.push_back(piece);
    } else if (!all_space(piece)) {
      if (doc_.elements.empty())
        err_.at_line(pos_, "not a VTK XML file: it starts with text, not with \"<?xml\" or \"<VTKFile\"");
      err_.at_line(pos_, "text after the end of the <" + element_name(0) + "> element");
    }
    pos_ = end;
  }

  /// Comments, `<?...?>`, CDATA (kept as text) and `<!...>`; false if `pos_` starts none of them.
  bool skip_markup() {
    const std::string_view rest = text_.substr(pos_);
    if (rest.starts_with("<!--")) {
      const std::size_t end = text_.find("-->", pos_ + 4);
      if (end == npos) err_.at_line(pos_, "a comment \"<!--\" is never closed with \"-->\" (is the file truncated?)");
      pos_ = end + 3;
      return true;
    }
    if (rest.starts_with("<?")) {
      const std::size_t end = text_.find("?>", pos_ + 2);
      if (end == npos) err_.at_line(pos_, "\"<?\" is never closed with \"?>\" (is the file truncated?)");
      pos_ = end + 2;
      return true;
    }
    if (rest.starts_with("<![CDATA[")) {
      const std::size_t end = text_.find("]]>", pos_ + 9);
      if (end == npos) err_.at_line(pos_, "a CDATA section is never closed with \"]]>\" (is the file truncated?)");
      if (open_.empty()) err_.at_line(pos_, "a CDATA section outside of any element");
      doc_.elements[open_.back()].text.push_back(text_.substr(pos_ + 9, end - pos_ - 9));
      pos_ = end + 3;
      return true;
    }
    if (rest.starts_with("<!")) {  // <!DOCTYPE ...>
      const std::size_t end = text_.find('>', pos_);
      if (end == npos) err_.at_line(pos_, "\"<!\" is never closed with '>' (is the file truncated?)");
      pos_ = end + 1;
      return true;
    }
    return false;
  }

  void end_tag() {
    std::size_t p = pos_ + 2;
    const std::string_view name = read_name(p, "an element name after \"</\"");
    skip_space(p);
    if (p >= n_ || text_[p] != '>') err_.at_line(p, "the end tag </" + std::string(name) + " is not closed with '>'");
    if (open_.empty()) err_.at_line(pos_, "the end tag </" + std::string(name) + "> has no start tag");
    const XmlElement& top = doc_.elements[open_.back()];
    if (top.name != name)
      err_.at_line(pos_, "the end tag </" + std::string(name) + "> does not match <" + std::string(top.name) +
                             "> of line " + std::to_string(err_.line_of(top.offset)));
    open_.pop_back();
    if (open_.empty()) root_closed_ = true;
    pos_ = p + 1;
  }

  void start_tag() {
    if (root_closed_) err_.at_line(pos_, "a second top-level element after the end of <" + element_name(0) + ">");
    if (open_.size() >= kMaxDepth)
      err_.at_line(pos_, "elements are nested more than " + std::to_string(kMaxDepth) + " deep");
    XmlElement element;
    element.offset = pos_;
    std::size_t p = pos_ + 1;
    element.name = read_name(p, "an element name after '<'");
    std::string tag = "<";  // appended, not "<" + std::string(...): GCC 12 warns falsely (-Wrestrict) on that here
    tag.append(element.name).append(">");
    const bool self_closing = read_attributes(element, tag, p);
    const std::size_t index = doc_.elements.size();
    if (!open_.empty()) doc_.elements[open_.back()].children.push_back(index);
    const bool appended = element.name == "AppendedData" && !self_closing;
    std::string encoding;
    if (appended) {
      const std::string* e = element.attribute("encoding");
      if (e == nullptr) err_.at_line(pos_, "the <AppendedData> element has no encoding attribute (raw or base64)");
      encoding = *e;
    }
    doc_.elements.push_back(std::move(element));
    pos_ = p;
    if (self_closing) {
      if (open_.empty()) root_closed_ = true;
      return;
    }
    open_.push_back(index);
    if (appended) appended_section(index, encoding, p);
  }

  /// The attributes of the start tag of `element` (`tag` in messages) from `p` up to and including
  /// its '>' or "/>"; true if the tag closes itself.
  bool read_attributes(XmlElement& element, const std::string& tag, std::size_t& p) const {
    while (true) {
      const std::size_t before_space = p;
      skip_space(p);
      if (p >= n_) err_.at_line(pos_, "the tag " + tag + " is never closed with '>' (is the file truncated?)");
      if (text_[p] == '>') {
        ++p;
        return false;
      }
      if (text_[p] == '/') {
        if (p + 1 < n_ && text_[p + 1] == '>') {
          p += 2;
          return true;
        }
        err_.at_line(p, "'/' in the tag " + tag + " is not followed by '>'");
      }
      if (p == before_space && !element.attributes.empty())
        err_.at_line(p, "the attributes of " + tag + " must be separated by spaces");
      const std::size_t key_at = p;
      const std::string_view key = read_name(p, "an attribute name or '>' in the tag " + tag);
      skip_space(p);
      if (p >= n_ || text_[p] != '=')
        err_.at_line(p, "the attribute " + std::string(key) + " of " + tag + " has no '=' and value");
      ++p;
      skip_space(p);
      if (p >= n_ || (text_[p] != '"' && text_[p] != '\''))
        err_.at_line(p, "the value of the attribute " + std::string(key) + " of " + tag + " is not in quotes");
      const std::size_t close = text_.find(text_[p], p + 1);
      if (close == npos)
        err_.at_line(p, "the value of the attribute " + std::string(key) + " of " + tag +
                            " has no closing quote (is the file truncated?)");
      const std::string_view raw = text_.substr(p + 1, close - p - 1);
      if (raw.find('<') != npos)
        err_.at_line(
            p, "the value of the attribute " + std::string(key) + " of " + tag + " contains '<' (is a quote missing?)");
      if (element.attribute(key) != nullptr)
        err_.at_line(key_at, "the tag " + tag + " has the attribute " + std::string(key) + " twice");
      element.attributes.push_back({key, unescape(raw, p + 1, err_)});
      p = close + 1;
    }
  }

  /// The open <AppendedData> element `index`, whose start tag ends at `p`: its bytes, from the '_'
  /// to the last "</AppendedData>" of the file, which then closes the element as usual.
  void appended_section(std::size_t index, const std::string& encoding, std::size_t p) {
    if (doc_.appended.present) err_.at_line(doc_.elements[index].offset, "the file has two <AppendedData> sections");
    if (encoding != "raw" && encoding != "base64")
      err_.at_line(doc_.elements[index].offset,
                   "the <AppendedData> encoding " + in_quotes(encoding) + " is neither raw nor base64");
    std::size_t q = p;
    skip_space(q);
    if (q >= n_ || text_[q] != '_') err_.at_line(q, "the data of <AppendedData> does not start with '_'");
    constexpr std::string_view kClose = "</AppendedData>";
    const std::size_t close = text_.rfind(kClose);
    if (close == npos || close <= q)
      err_.at_byte(q, "the <AppendedData> section is never closed with </AppendedData> (is the file truncated?)");
    doc_.appended.present = true;
    doc_.appended.base64 = encoding == "base64";
    doc_.appended.offset = q + 1;
    doc_.appended.bytes = text_.substr(q + 1, close - q - 1);
    pos_ = close;  // the end tag closes the element as usual
  }

  /// The checks at the end of the file: some element, and none left open.
  void finish() const {
    if (doc_.elements.empty()) err_.plain("not a VTK XML file: it holds no XML element");
    if (!open_.empty()) {
      const XmlElement& e = doc_.elements[open_.back()];
      err_.at_line(n_, "the file ends inside <" + std::string(e.name) + "> of line " +
                           std::to_string(err_.line_of(e.offset)) + " (is the file truncated?)");
    }
  }

  std::string_view text_;
  std::size_t n_;
  const Errors& err_;
  std::size_t pos_;
  XmlDocument doc_;
  std::vector<std::size_t> open_;  // elements not yet closed, outermost first
  bool root_closed_ = false;
};

}  // namespace

XmlDocument parse_xml(std::string_view text, const Errors& err) {
  return XmlParser(text, err).run();
}

}  // namespace surfrec::io::detail
