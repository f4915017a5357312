// The report page: a fixed HTML skeleton, its CSS, the data as inline JSON and the plotting script
// (report_script.cpp). Nothing is loaded from elsewhere, so the file can be mailed or archived alone.
#include "deflect/campaign/report.hpp"

#include <string>

namespace deflect::campaign {

namespace detail {
extern const char* const report_script;
}

namespace {

// Text inside <script> ends at the first "</"; JSON allows "\/" for "/", so escaping keeps the data intact.
std::string json_for_script(const nlohmann::json& data) {
  const std::string text = data.dump(-1, ' ', false, nlohmann::json::error_handler_t::replace);
  std::string out;
  out.reserve(text.size() + 64);
  for (std::size_t k = 0; k < text.size(); ++k) {
    if (text[k] == '<' && k + 1 < text.size() && text[k + 1] == '/') {
      out += "<\\/";
      ++k;
    } else {
      out += text[k];
    }
  }
  return out;
}

std::string escape_html(const std::string& text) {
  std::string out;
  for (const char c : text) {
    switch (c) {
      case '&': out += "&amp;"; break;
      case '<': out += "&lt;"; break;
      case '>': out += "&gt;"; break;
      case '"': out += "&quot;"; break;
      default: out += c;
    }
  }
  return out;
}

constexpr const char* style = R"CSS(
body { font: 14px/1.4 system-ui, sans-serif; margin: 24px; color: #222; max-width: 1400px; }
h1 { font-size: 22px; margin: 0 0 4px; } h2 { font-size: 17px; margin: 28px 0 6px; }
.small { color: #666; font-size: 12px; }
.figures { display: flex; flex-wrap: wrap; gap: 12px; }
svg.plot { background: #fff; border: 1px solid #ddd; }
svg .title { font-size: 12px; font-weight: 600; } svg .tick { font-size: 10px; fill: #444; }
svg .label { font-size: 11px; } svg .grid { stroke: #eee; } svg .frame { fill: none; stroke: #888; }
svg .axis { stroke: #666; } svg .band { fill: #1a7f37; fill-opacity: 0.12; }
svg .band-centre { stroke: #1a7f37; stroke-opacity: 0.5; stroke-dasharray: 2,2; }
svg circle.success { stroke: #000; stroke-width: 1.2; }
table { border-collapse: collapse; font-size: 12px; margin: 6px 0 18px; }
caption { text-align: left; font-weight: 600; padding: 4px 0; }
th, td { border: 1px solid #ddd; padding: 2px 6px; text-align: right; } th { background: #f4f4f4; }
tr.success td { background: #eaf6ec; }
#report-status { color: #999; font-size: 11px; margin-top: 30px; }
h3 { font-size: 14px; margin: 14px 0 2px; } svg.slice { border: 1px solid #ddd; }
)CSS";

// The slice pictures as static markup: deflect drew them (campaign/slice.cpp), the script only counts
// them. One block per run, one row of fields per snapshot time.
std::string slices_section(const nlohmann::json& slices) {
  std::size_t pictures = 0;
  for (const auto& run : slices) pictures += run.at("pictures").size();
  std::string out = "<h2>Slices through the impact point along the impactor's path</h2>\n";
  out += "<div id=\"slices\" data-pictures=\"" + std::to_string(pictures) + "\">\n";
  if (slices.empty()) out += "<p class=\"small\">No run to slice (no finished run; see docs/report.md).</p>\n";
  for (const auto& run : slices) {
    out += "<div class=\"slice-run\"><h3>" + escape_html(run.at("label").get<std::string>()) + "</h3>\n";
    out += "<p class=\"small\">" + escape_html(run.at("run_dir").get<std::string>());
    if (run.contains("plane_from")) out += " · plane from " + escape_html(run.at("plane_from").get<std::string>());
    out += "</p>\n";
    for (const auto& note : run.at("notes")) out += "<p class=\"small\">" + escape_html(note.get<std::string>()) + "</p>\n";
    double row_time = -1.0;
    bool open = false;
    for (const auto& picture : run.at("pictures")) {
      const double time = picture.at("time_s").get<double>();
      if (!open || time != row_time) {
        if (open) out += "</div>\n";
        out += "<div class=\"figures\">";
        open = true;
        row_time = time;
      }
      out += picture.at("svg").get<std::string>();
    }
    if (open) out += "</div>\n";
    out += "</div>\n";
  }
  return out + "</div>\n";
}

}  // namespace

std::string report_html(const nlohmann::json& data) {
  const std::string title = escape_html(data.value("title", std::string("deflect report")));
  std::string page;
  page += "<!DOCTYPE html>\n<html lang=\"en\">\n<head>\n<meta charset=\"utf-8\">\n";
  page += "<meta name=\"generator\" content=\"deflect report\">\n<title>" + title + "</title>\n";
  page += "<style>" + std::string(style) + "</style>\n</head>\n<body>\n";
  page += "<h1>" + title + "</h1>\n<div id=\"summary\"></div>\n";
  page += "<noscript><p>This report draws its figures with JavaScript; the tables below need it too.</p></noscript>\n";
  page += "<h2>ΔV(t) and its extrapolation</h2>\n<div id=\"fig-histories\" class=\"figures\"></div>\n";
  page += "<h2>Inputs and ΔV∞: parallel coordinates</h2>\n<div id=\"fig-parallel\" class=\"figures\"></div>\n";
  page += "<h2>ΔV∞ against β∞, crater size against strength</h2>\n<div id=\"fig-scatter\" class=\"figures\"></div>\n";
  // The pictures travel as markup, not inside the script's data (where every quote would be escaped).
  nlohmann::json script_data = data;
  nlohmann::json slices = nlohmann::json::array();
  if (script_data.is_object() && script_data.contains("slices")) {
    slices = script_data.at("slices");
    script_data.erase("slices");
  }
  page += slices_section(slices);
  page += "<h2>Successful parameter sets</h2>\n<div id=\"tab-success\"></div>\n";
  page += "<h2>Every run: ΔV(t) with its fit</h2>\n<div id=\"fig-panels\" class=\"figures\"></div>\n";
  page += "<details><summary>All runs (table)</summary><div id=\"tab-all\"></div></details>\n";
  page += "<div id=\"report-status\">REPORT-NOT-RUN</div>\n";
  page += "<script type=\"application/json\" id=\"report-data\">" + json_for_script(script_data) + "</script>\n";
  page += "<script>" + std::string(detail::report_script) + "</script>\n</body>\n</html>\n";
  return page;
}

}  // namespace deflect::campaign
