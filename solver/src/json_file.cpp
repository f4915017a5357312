// read_json_file: the one reader of every JSON file a user hands deflect (run specs, campaign
// configs, material and verification files). Stricter than nlohmann::json::parse: a key given twice
// in one object is refused (the plain parser silently keeps the last one), and every failure names
// the file, the line and column or the JSON pointer.
#include "deflect/solver/config.hpp"

#include <filesystem>
#include <fstream>
#include <sstream>

namespace deflect::solver {

namespace {

using json = nlohmann::json;

std::string escape_pointer_token(const std::string& key) {
  std::string out;
  for (char c : key) {
    if (c == '~') out += "~0";
    else if (c == '/') out += "~1";
    else out += c;
  }
  return out;
}

// Line and column (1-based) of byte offset `at` in `text`.
std::pair<std::size_t, std::size_t> line_and_column(const std::string& text, std::size_t at) {
  std::size_t line = 1, column = 1;
  for (std::size_t i = 0; i < at && i < text.size(); ++i) {
    if (text[i] == '\n') {
      ++line;
      column = 1;
    } else {
      ++column;
    }
  }
  return {line, column};
}

// Builds the DOM like nlohmann's own SAX DOM parser, keeping the JSON pointer of the current value
// so that a duplicate key can be named.
class StrictDomBuilder : public json::json_sax_t {
 public:
  StrictDomBuilder(json& root, std::string path, const std::string& text)
      : root_(root), path_(std::move(path)), text_(text) {}

  bool null() override { return add(json(nullptr)); }
  bool boolean(bool value) override { return add(json(value)); }
  bool number_integer(number_integer_t value) override { return add(json(value)); }
  bool number_unsigned(number_unsigned_t value) override { return add(json(value)); }
  bool number_float(number_float_t value, const string_t&) override { return add(json(value)); }
  bool string(string_t& value) override { return add(json(std::move(value))); }
  bool binary(binary_t& value) override { return add(json::binary(std::move(value))); }

  bool start_object(std::size_t) override {
    check_depth();
    return open(json::object());
  }
  bool key(string_t& key) override {
    Frame& frame = stack_.back();
    if (frame.node->contains(key)) {
      throw ConfigError(path_ + ": " + pointer() + "/" + escape_pointer_token(key) +
                        ": the key appears twice in one object (JSON leaves the meaning open; keep one)");
    }
    frame.key = key;
    return true;
  }
  bool end_object() override { return close(); }
  bool start_array(std::size_t) override {
    check_depth();
    return open(json::array());
  }
  bool end_array() override { return close(); }

  // `offset` counts the bytes read up to the offending token, also for errors (e.g. 1e400) whose
  // own message carries no position.
  bool parse_error(std::size_t offset, const std::string& last_token, const nlohmann::detail::exception& error) override {
    const auto [line, column] = line_and_column(text_, offset > 0 ? offset - 1 : 0);
    std::ostringstream message;
    message << path_ << ": line " << line << ", column " << column << ": not valid JSON";
    const std::string what = error.what();
    if (error.id == 406) {
      message << ": the number " << last_token << " is outside the range of a double (about +-1.8e308)";
    } else {
      const auto colon = what.find(": ", what.find("parse error"));
      message << ": " << (colon == std::string::npos ? what : what.substr(colon + 2));
    }
    throw ConfigError(message.str());
  }

 private:
  struct Frame {
    json* node;
    std::string key;  // the key whose value comes next (objects)
  };

  // nlohmann's copy and comparison recurse: a document nested 200,000 deep overflows the stack
  // (a run spec is copied). deflect's own files nest fewer than ten levels.
  static constexpr std::size_t max_depth = 256;
  void check_depth() const {
    if (stack_.size() < max_depth) return;
    throw ConfigError(path_ + ": " + (stack_.empty() ? std::string("/") : pointer_of_top()) +
                      ": nested deeper than " + std::to_string(max_depth) + " levels");
  }
  std::string pointer_of_top() const {
    std::string out = pointer();
    const Frame& top = stack_.back();
    out += '/';
    out += top.node->is_object() ? escape_pointer_token(top.key) : std::to_string(top.node->size());
    return out;
  }

  json* slot() {
    if (stack_.empty()) return &root_;
    Frame& frame = stack_.back();
    if (frame.node->is_object()) return &(*frame.node)[frame.key];
    frame.node->push_back(json());
    return &frame.node->back();
  }
  bool add(json value) {
    *slot() = std::move(value);
    return true;
  }
  bool open(json empty) {
    json* target = slot();
    *target = std::move(empty);
    stack_.push_back({target, {}});
    return true;
  }
  bool close() {
    stack_.pop_back();
    return true;
  }
  std::string pointer() const {
    std::string out;
    // Frame i sits in frame i - 1 under that frame's current key (or as its last element).
    for (std::size_t i = 1; i < stack_.size(); ++i) {
      const Frame& parent = stack_[i - 1];
      // Appended piecewise: GCC 12 warns falsely (-Wrestrict) on "literal" + std::string&& at -O3.
      out += '/';
      out += parent.node->is_object() ? escape_pointer_token(parent.key) : std::to_string(parent.node->size() - 1);
    }
    return out;
  }

  json& root_;
  std::string path_;
  const std::string& text_;
  std::vector<Frame> stack_;
};

}  // namespace

nlohmann::json parse_json_text(const std::string& text, const std::string& name) {
  if (text.find_first_not_of(" \t\r\n") == std::string::npos)
    throw ConfigError(name + ": the file is empty (expected a JSON object)");
  json document;
  StrictDomBuilder builder(document, name, text);
  json::sax_parse(text, &builder);
  return document;
}

nlohmann::json read_json_file(const std::string& path) {
  std::error_code ec;
  if (std::filesystem::is_directory(path, ec)) throw ConfigError(path + ": is a folder, expected a JSON file");
  std::ifstream in(path, std::ios::binary);
  if (!in) throw ConfigError(path + ": cannot open the file");
  std::ostringstream buffer;
  buffer << in.rdbuf();
  return parse_json_text(buffer.str(), path);
}

}  // namespace deflect::solver
