// Writing query results as an aligned table, CSV or JSON.
#include "deflect/campaign/query.hpp"

#include <algorithm>
#include <cstdio>
#include <iomanip>
#include <ostream>
#include <stdexcept>

namespace deflect::campaign {

OutputFormat output_format_from_string(const std::string& name) {
  if (name == "table") return OutputFormat::table;
  if (name == "csv") return OutputFormat::csv;
  if (name == "json") return OutputFormat::json;
  throw std::invalid_argument("unknown format '" + name + "' (expected table, csv or json)");
}

namespace {

std::string short_number(double v) {
  char buffer[32];
  std::snprintf(buffer, sizeof buffer, "%.4g", v);
  return buffer;
}

std::string cell(const nlohmann::ordered_json& v) {
  if (v.is_null()) return "-";
  if (v.is_boolean()) return v.get<bool>() ? "yes" : "no";
  if (v.is_number_integer()) return std::to_string(v.get<std::int64_t>());
  if (v.is_number()) return short_number(v.get<double>());
  if (v.is_string()) return v.get<std::string>();
  return v.dump();
}

std::string csv_cell(const nlohmann::ordered_json& v) {
  if (v.is_null()) return "";
  if (v.is_boolean()) return v.get<bool>() ? "1" : "0";
  if (v.is_string()) {
    const auto s = v.get<std::string>();
    if (s.find_first_of(",\"\n") == std::string::npos) return s;
    std::string quoted = "\"";
    for (char c : s) quoted += c == '"' ? std::string("\"\"") : std::string(1, c);
    return quoted + "\"";
  }
  return v.dump();  // shortest round-trip representation
}

void write_aligned(std::ostream& out, const std::vector<std::string>& header,
                   const std::vector<std::vector<std::string>>& body) {
  std::vector<std::size_t> width(header.size());
  for (std::size_t j = 0; j < header.size(); ++j) width[j] = header[j].size();
  for (const auto& row : body)
    for (std::size_t j = 0; j < row.size(); ++j) width[j] = std::max(width[j], row[j].size());
  const auto line = [&](const std::vector<std::string>& row) {
    for (std::size_t j = 0; j < row.size(); ++j)
      out << (j ? "  " : "") << std::setw(static_cast<int>(width[j])) << row[j];
    out << "\n";
  };
  line(header);
  for (const auto& row : body) line(row);
}

// The table shows what a reader scans for; csv and json carry every column.
std::vector<std::string> table_columns(const std::vector<std::string>& axes) {
  std::vector<std::string> c{"run_id", "state"};
  c.insert(c.end(), axes.begin(), axes.end());
  for (const char* name : {"delta_v_m_s", "beta", "initial_mass_kg", "bulk_density_kg_m3", "poisson_ratio",
                           "strength_class", "crater_width_m", "crater_depth_m", "damaged_mass_fraction",
                           "disruption_risk", "success"})
    c.emplace_back(name);
  return c;
}

nlohmann::ordered_json ranges_json(const std::vector<ColumnSummary>& ranges) {
  nlohmann::ordered_json r = nlohmann::ordered_json::object();
  for (const auto& s : ranges)
    r[s.column] = s.count ? nlohmann::ordered_json{{"count", s.count}, {"min", s.min}, {"max", s.max}, {"mean", s.mean}}
                          : nlohmann::ordered_json{{"count", 0}, {"min", nullptr}, {"max", nullptr}, {"mean", nullptr}};
  return r;
}

}  // namespace

void write_query_result(std::ostream& out, const QueryResult& result, OutputFormat format, bool ranges_only) {
  const auto& axes = result.campaign.axis_names;
  if (format == OutputFormat::json) {
    nlohmann::ordered_json doc;
    doc["campaign"] = result.campaign.name;
    doc["count"] = result.rows.size();
    if (!ranges_only) {
      doc["runs"] = nlohmann::ordered_json::array();
      for (const auto& row : result.rows) doc["runs"].push_back(row.columns(axes));
    }
    doc["ranges"] = ranges_json(result.ranges);
    out << doc.dump(2) << "\n";
    return;
  }
  if (format == OutputFormat::csv) {
    if (ranges_only) {
      out << "column,count,min,max,mean\n";
      for (const auto& s : result.ranges) {
        out << s.column << "," << s.count;
        if (s.count)
          out << "," << nlohmann::json(s.min).dump() << "," << nlohmann::json(s.max).dump() << ","
              << nlohmann::json(s.mean).dump() << "\n";
        else
          out << ",,,\n";
      }
      return;
    }
    const QueryRow blank;
    const auto header = blank.columns(axes);
    bool first = true;
    for (const auto& [key, value] : header.items()) {
      out << (first ? "" : ",") << key;
      first = false;
    }
    out << "\n";
    for (const auto& row : result.rows) {
      first = true;
      const auto columns = row.columns(axes);  // items() would dangle on a temporary
      for (const auto& [key, value] : columns.items()) {
        out << (first ? "" : ",") << csv_cell(value);
        first = false;
      }
      out << "\n";
    }
    return;
  }
  // table
  out << "campaign " << result.campaign.name << ": " << result.rows.size() << " run(s)\n";
  if (!ranges_only && !result.rows.empty()) {
    auto names = table_columns(axes);
    if (std::any_of(result.rows.begin(), result.rows.end(), [](const QueryRow& r) { return r.rerun; }))
      names.insert(names.begin() + 1, "rerun_of");
    std::vector<std::vector<std::string>> body;
    for (const auto& row : result.rows) {
      const auto c = row.columns(axes);
      std::vector<std::string> cells;
      for (const auto& name : names) {
        std::string text = cell(c.at(name));
        if (name == "poisson_ratio" && row.poisson_doubtful) text += "!";
        cells.push_back(text);
      }
      body.push_back(std::move(cells));
    }
    write_aligned(out, names, body);
    out << "(delta_v_m_s and beta are the extrapolated values where a fit exists; '!' marks a Poisson ratio "
           "outside 0-0.45)\n";
  }
  if (!result.rows.empty()) {
    out << "\nranges over the selection:\n";
    std::vector<std::vector<std::string>> body;
    for (const auto& s : result.ranges)
      body.push_back({s.column, std::to_string(s.count), s.count ? short_number(s.min) : "-",
                      s.count ? short_number(s.max) : "-", s.count ? short_number(s.mean) : "-"});
    write_aligned(out, {"column", "count", "min", "max", "mean"}, body);
  }
}

}  // namespace deflect::campaign
