#pragma once
// Shared by the output-module tests: a scratch directory per test and a tiny XML reader, so the XDMF
// check needs no third-party parser.
#include <unistd.h>

#include <cctype>
#include <cstdlib>
#include <filesystem>
#include <map>
#include <memory>
#include <stdexcept>
#include <string>
#include <vector>

namespace deflect::test_io {

// A fresh directory under $TMPDIR, removed with everything in it when the test ends.
class ScratchDirectory {
 public:
  ScratchDirectory() {
    std::string pattern = (std::filesystem::temp_directory_path() / "deflect-io-XXXXXX").string();
    if (::mkdtemp(pattern.data()) == nullptr) throw std::runtime_error("mkdtemp failed");
    path_ = pattern;
  }
  ~ScratchDirectory() {
    std::error_code ignored;
    std::filesystem::remove_all(path_, ignored);
  }
  ScratchDirectory(const ScratchDirectory&) = delete;
  ScratchDirectory& operator=(const ScratchDirectory&) = delete;
  std::string file(const std::string& name) const { return (path_ / name).string(); }
  const std::filesystem::path& path() const { return path_; }

 private:
  std::filesystem::path path_;
};

struct XmlElement {
  std::string name;
  std::map<std::string, std::string> attributes;
  std::string text;  // concatenated character data directly inside this element, entities decoded
  std::vector<std::unique_ptr<XmlElement>> children;

  std::vector<const XmlElement*> children_named(const std::string& child_name) const {
    std::vector<const XmlElement*> found;
    for (const auto& child : children)
      if (child->name == child_name) found.push_back(child.get());
    return found;
  }
  const XmlElement& only_child(const std::string& child_name) const {
    const auto found = children_named(child_name);
    if (found.size() != 1)
      throw std::runtime_error("<" + name + "> has " + std::to_string(found.size()) + " <" + child_name + "> children");
    return *found.front();
  }
  const std::string& attribute(const std::string& key) const {
    const auto found = attributes.find(key);
    if (found == attributes.end()) throw std::runtime_error("<" + name + "> has no attribute " + key);
    return found->second;
  }
};

// Well-formedness parser for the XML subset XDMF uses (declaration, DOCTYPE, comments, elements,
// attributes, text, the five predefined entities). Throws std::runtime_error on malformed input.
class XmlParser {
 public:
  explicit XmlParser(std::string text) : text_(std::move(text)) {}

  std::unique_ptr<XmlElement> parse_document() {
    skip_misc();
    auto root = parse_element();
    skip_misc();
    if (position_ != text_.size()) fail("content after the root element");
    return root;
  }

 private:
  [[noreturn]] void fail(const std::string& what) const {
    throw std::runtime_error("XML: " + what + " at offset " + std::to_string(position_));
  }
  bool starts_with(const std::string& token) const { return text_.compare(position_, token.size(), token) == 0; }
  void skip_space() {
    while (position_ < text_.size() && std::isspace(static_cast<unsigned char>(text_[position_]))) ++position_;
  }
  void skip_past(const std::string& terminator) {
    const auto end = text_.find(terminator, position_);
    if (end == std::string::npos) fail("missing " + terminator);
    position_ = end + terminator.size();
  }
  void skip_misc() {  // whitespace, <?...?>, <!DOCTYPE ...>, <!-- ... -->
    while (true) {
      skip_space();
      if (starts_with("<?")) skip_past("?>");
      else if (starts_with("<!--")) skip_past("-->");
      else if (starts_with("<!DOCTYPE")) skip_past(">");
      else return;
    }
  }
  std::string parse_name() {
    const std::size_t begin = position_;
    while (position_ < text_.size() && (std::isalnum(static_cast<unsigned char>(text_[position_])) ||
                                        text_[position_] == '_' || text_[position_] == ':' ||
                                        text_[position_] == '-' || text_[position_] == '.'))
      ++position_;
    if (position_ == begin) fail("expected a name");
    return text_.substr(begin, position_ - begin);
  }
  std::string decode(const std::string& raw) const {
    static const std::map<std::string, char> entities{
        {"amp", '&'}, {"lt", '<'}, {"gt", '>'}, {"quot", '"'}, {"apos", '\''}};
    std::string decoded;
    for (std::size_t i = 0; i < raw.size(); ++i) {
      if (raw[i] == '<') fail("raw '<' in text");
      if (raw[i] != '&') {
        decoded += raw[i];
        continue;
      }
      const auto semicolon = raw.find(';', i);
      if (semicolon == std::string::npos) fail("unterminated entity");
      const auto entity = entities.find(raw.substr(i + 1, semicolon - i - 1));
      if (entity == entities.end()) fail("unknown entity");
      decoded += entity->second;
      i = semicolon;
    }
    return decoded;
  }
  std::unique_ptr<XmlElement> parse_element() {
    if (!starts_with("<")) fail("expected '<'");
    ++position_;
    auto element = std::make_unique<XmlElement>();
    element->name = parse_name();
    while (true) {
      skip_space();
      if (starts_with("/>")) {
        position_ += 2;
        return element;
      }
      if (starts_with(">")) {
        ++position_;
        break;
      }
      const std::string key = parse_name();
      skip_space();
      if (!starts_with("=")) fail("expected '=' after attribute " + key);
      ++position_;
      skip_space();
      const char quote = position_ < text_.size() ? text_[position_] : '\0';
      if (quote != '"' && quote != '\'') fail("expected a quoted value for " + key);
      const auto end = text_.find(quote, position_ + 1);
      if (end == std::string::npos) fail("unterminated attribute value");
      if (!element->attributes.emplace(key, decode(text_.substr(position_ + 1, end - position_ - 1))).second)
        fail("duplicate attribute " + key);
      position_ = end + 1;
    }
    while (true) {
      if (position_ >= text_.size()) fail("unclosed <" + element->name + ">");
      if (starts_with("<!--")) {
        skip_past("-->");
      } else if (starts_with("</")) {
        position_ += 2;
        if (parse_name() != element->name) fail("mismatched end tag for <" + element->name + ">");
        skip_space();
        if (!starts_with(">")) fail("expected '>'");
        ++position_;
        return element;
      } else if (starts_with("<")) {
        element->children.push_back(parse_element());
      } else {
        const auto end = text_.find('<', position_);
        if (end == std::string::npos) fail("unclosed <" + element->name + ">");
        element->text += decode(text_.substr(position_, end - position_));
        position_ = end;
      }
    }
  }

  std::string text_;
  std::size_t position_ = 0;
};

}  // namespace deflect::test_io
