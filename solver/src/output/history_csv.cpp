// The history's text sidecar: line formats and read_history_csv.
#include <cerrno>
#include <charconv>
#include <cstring>
#include <fstream>
#include <sstream>
#include <stdexcept>

#include "output/history_format.hpp"

namespace deflect::solver::output {

namespace detail {

std::string csv_header_line(const std::vector<HistoryWriter::Column>& columns) {
  std::string line;
  for (std::size_t i = 0; i < columns.size(); ++i) {
    if (i > 0) line += ',';
    line += columns[i].name + " [" + columns[i].unit + "]";
  }
  return line + '\n';
}

std::string csv_row_line(std::span<const double> row) {
  std::string line;
  line.reserve(row.size() * 24 + 1);
  char number[32];
  for (std::size_t i = 0; i < row.size(); ++i) {
    if (i > 0) line += ',';
    const auto result = std::to_chars(number, number + sizeof number, row[i]);
    line.append(number, result.ptr);
  }
  return line + '\n';
}

}  // namespace detail

std::string history_csv_path_for(const std::string& history_path) { return history_path + ".csv"; }

namespace {

std::vector<std::string> split_commas(const std::string& line) {
  std::vector<std::string> parts;
  std::size_t begin = 0;
  while (true) {
    const std::size_t comma = line.find(',', begin);
    parts.push_back(line.substr(begin, comma == std::string::npos ? std::string::npos : comma - begin));
    if (comma == std::string::npos) return parts;
    begin = comma + 1;
  }
}

bool ends_with(const std::string& text, const std::string& suffix) {
  return text.size() >= suffix.size() && text.compare(text.size() - suffix.size(), suffix.size(), suffix) == 0;
}

}  // namespace

HistoryData read_history_csv(const std::string& path) {
  const std::string csv_path = ends_with(path, ".csv") ? path : history_csv_path_for(path);
  std::ifstream file(csv_path, std::ios::binary);
  if (!file) throw std::runtime_error(csv_path + ": cannot open: " + std::strerror(errno));
  std::ostringstream buffer;
  buffer << file.rdbuf();
  const std::string text = buffer.str();

  HistoryData history;
  history.attributes = nlohmann::json::object();
  std::size_t begin = 0;
  std::size_t line_number = 0;
  // Only '\n'-terminated lines count: a row is written with one write() and ends with '\n', so an
  // unterminated tail is a row the writer had not finished (still running, or killed mid-write).
  for (std::size_t end = text.find('\n'); end != std::string::npos; begin = end + 1, end = text.find('\n', begin)) {
    const std::string line = text.substr(begin, end - begin);
    ++line_number;
    const auto fields = split_commas(line);
    if (line_number == 1) {
      for (const auto& field : fields) {
        const std::size_t open = field.rfind(" [");
        if (open == std::string::npos || field.empty() || field.back() != ']')
          throw std::runtime_error(csv_path + ": header column '" + field + "' is not of the form 'name [unit]'");
        history.names.push_back(field.substr(0, open));
        history.units.push_back(field.substr(open + 2, field.size() - open - 3));
      }
      continue;
    }
    if (fields.size() != history.names.size())
      throw std::runtime_error(csv_path + ": line " + std::to_string(line_number) + " has " +
                               std::to_string(fields.size()) + " values for " + std::to_string(history.names.size()) +
                               " columns");
    std::vector<double> row(fields.size());
    for (std::size_t i = 0; i < fields.size(); ++i) {
      const char* first = fields[i].data();
      const char* last = first + fields[i].size();
      const auto result = std::from_chars(first, last, row[i]);
      if (result.ec != std::errc() || result.ptr != last)
        throw std::runtime_error(csv_path + ": line " + std::to_string(line_number) + ": '" + fields[i] +
                                 "' is not a number");
    }
    history.rows.push_back(std::move(row));
  }
  if (line_number == 0) throw std::runtime_error(csv_path + ": no complete header line");
  return history;
}

}  // namespace deflect::solver::output
