// Bootstrap regression of ΔV∞ and β∞ against each input (docs/query.md, "trends").
#include "deflect/campaign/analyze.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <iomanip>
#include <ostream>
#include <random>
#include <stdexcept>

namespace deflect::campaign {

namespace {

struct Line {
  double slope = 0.0;
  double intercept = 0.0;
  bool ok = false;
};

// Least squares y = a + b x, from centred sums for accuracy.
Line least_squares(const std::vector<double>& x, const std::vector<double>& y) {
  const double n = static_cast<double>(x.size());
  double mx = 0.0, my = 0.0;
  for (std::size_t i = 0; i < x.size(); ++i) {
    mx += x[i];
    my += y[i];
  }
  mx /= n;
  my /= n;
  double sxx = 0.0, sxy = 0.0;
  for (std::size_t i = 0; i < x.size(); ++i) {
    sxx += (x[i] - mx) * (x[i] - mx);
    sxy += (x[i] - mx) * (y[i] - my);
  }
  // All x equal (to round-off of their spread): no slope.
  if (!(sxx > 1e-300) || sxx <= 1e-24 * std::max(1.0, mx * mx) * n) return {};
  const double b = sxy / sxx;
  return {b, my - b * mx, true};
}

double percentile(std::vector<double> sorted_values, double q) {
  std::sort(sorted_values.begin(), sorted_values.end());
  const double position = q * static_cast<double>(sorted_values.size() - 1);
  const auto lo = static_cast<std::size_t>(std::floor(position));
  const auto hi = std::min(lo + 1, sorted_values.size() - 1);
  const double w = position - static_cast<double>(lo);
  return sorted_values[lo] * (1.0 - w) + sorted_values[hi] * w;
}

std::optional<std::string> declared_scale(const nlohmann::json& axes, const std::string& axis) {
  if (axes.is_object() && axes.contains(axis) && axes.at(axis).is_object() && axes.at(axis).contains("scale") &&
      axes.at(axis).at("scale").is_string())
    return axes.at(axis).at("scale").get<std::string>();
  if (axes.is_array())
    for (const auto& a : axes)
      if (a.is_object() && a.value("name", std::string()) == axis && a.contains("scale") && a.at("scale").is_string())
        return a.at("scale").get<std::string>();
  return std::nullopt;
}

}  // namespace

BootstrapSlope bootstrap_slope(std::span<const double> x, std::span<const double> y, std::span<const double> y_sd,
                               std::size_t resamples, std::uint64_t seed) {
  if (x.size() != y.size() || (!y_sd.empty() && y_sd.size() != y.size()))
    throw std::invalid_argument("bootstrap_slope: x, y (and y_sd) must have the same length");
  if (x.size() < 3) throw std::invalid_argument("bootstrap_slope: needs at least 3 points, got " + std::to_string(x.size()));
  const std::vector<double> xs(x.begin(), x.end()), ys(y.begin(), y.end());
  const Line all = least_squares(xs, ys);
  if (!all.ok) throw std::invalid_argument("bootstrap_slope: all x values are equal");
  BootstrapSlope out;
  out.points = x.size();
  out.slope = all.slope;
  out.intercept = all.intercept;

  std::mt19937_64 rng(seed);
  std::uniform_int_distribution<std::size_t> pick(0, x.size() - 1);
  std::normal_distribution<double> normal(0.0, 1.0);
  std::vector<double> rx(x.size()), ry(x.size()), slopes;
  slopes.reserve(resamples);
  for (std::size_t r = 0; r < resamples; ++r) {
    for (std::size_t i = 0; i < x.size(); ++i) {
      const std::size_t k = pick(rng);
      rx[i] = x[k];
      ry[i] = y[k];
      if (!y_sd.empty() && std::isfinite(y_sd[k]) && y_sd[k] > 0) ry[i] += y_sd[k] * normal(rng);
    }
    const Line line = least_squares(rx, ry);
    if (line.ok) slopes.push_back(line.slope);
  }
  out.resamples_used = slopes.size();
  if (slopes.empty()) return out;
  double sum = 0.0;
  for (double s : slopes) sum += s;
  out.mean = sum / static_cast<double>(slopes.size());
  double ss = 0.0;
  for (double s : slopes) ss += (s - out.mean) * (s - out.mean);
  out.sd = slopes.size() > 1 ? std::sqrt(ss / static_cast<double>(slopes.size() - 1)) : 0.0;
  out.low = percentile(slopes, 0.025);
  out.high = percentile(slopes, 0.975);
  return out;
}

bool axis_is_log(const db::CampaignRecord& campaign, const std::vector<db::PhaseRecord>& phases,
                 const std::string& axis, const std::vector<double>& values) {
  bool declared = false, log = false;
  const auto consider = [&](const nlohmann::json& axes) {
    if (const auto scale = declared_scale(axes, axis)) {
      declared = true;
      log = log || *scale == "log" || *scale == "log10";
    }
  };
  for (const auto& phase : phases) {
    if (phase.config.is_object() && phase.config.contains("axes")) consider(phase.config.at("axes"));
    const nlohmann::json::json_pointer nested("/space/axes");
    if (phase.config.is_object() && phase.config.contains(nested)) consider(phase.config.at(nested));
  }
  const nlohmann::json::json_pointer config_phases("/campaign/phases");
  if (campaign.config.is_object() && campaign.config.contains(config_phases) && campaign.config.at(config_phases).is_array())
    for (const auto& phase : campaign.config.at(config_phases))
      if (phase.is_object() && phase.contains("axes")) consider(phase.at("axes"));
  if (declared) return log;
  if (values.empty()) return false;
  const auto [lo, hi] = std::minmax_element(values.begin(), values.end());
  return *lo > 0 && *hi / *lo > 100.0;
}

std::vector<Trend> fit_trends(const std::vector<QueryRow>& rows, const db::CampaignRecord& campaign,
                              const std::vector<db::PhaseRecord>& phases, const TrendOptions& options) {
  std::vector<Trend> trends;
  for (const auto& axis : campaign.axis_names) {
    std::vector<double> all_values;
    for (const auto& row : rows)
      if (const auto it = row.run.parameters.find(axis); it != row.run.parameters.end()) all_values.push_back(it->second);
    const bool log = axis_is_log(campaign, phases, axis, all_values);
    for (const char* output : {"delta_v_m_s", "beta"}) {
      Trend t;
      t.input = axis;
      t.log10_input = log;
      t.output = output;
      std::vector<double> x, y, sd;
      for (const auto& row : rows) {
        const auto it = row.run.parameters.find(axis);
        const auto value = t.output == "beta" ? row.beta : row.delta_v_m_s;
        if (it == row.run.parameters.end() || !value) continue;
        if (log && !(it->second > 0)) continue;
        x.push_back(log ? std::log10(it->second) : it->second);
        y.push_back(*value);
        std::optional<double> stderr_value;
        // Only an extrapolated value has a standard error (outcome.hpp); an end value is exact.
        if (row.metrics && t.output == "beta" && row.beta_extrapolated) stderr_value = row.metrics->beta_inf_stderr;
        if (row.metrics && t.output != "beta" && row.delta_v_extrapolated) stderr_value = row.metrics->delta_v_inf_stderr_m_s;
        sd.push_back(options.perturb_by_stderr && stderr_value ? *stderr_value : std::nan(""));
      }
      try {
        // One seed per (axis, output), so adding an axis does not change the others' numbers.
        const std::uint64_t seed = options.seed ^ (std::hash<std::string>{}(axis + "/" + output) * 0x9e3779b97f4a7c15ULL);
        t.fit = bootstrap_slope(x, y, sd, options.resamples, seed);
      } catch (const std::invalid_argument& e) {
        t.note = e.what();
      }
      trends.push_back(std::move(t));
    }
  }
  return trends;
}

void write_trends(std::ostream& out, const std::vector<Trend>& trends, std::size_t runs, OutputFormat format) {
  if (format == OutputFormat::json) {
    nlohmann::ordered_json doc;
    doc["runs"] = runs;
    doc["trends"] = nlohmann::ordered_json::array();
    for (const auto& t : trends) {
      nlohmann::ordered_json j{{"input", t.input}, {"log10_input", t.log10_input}, {"output", t.output}};
      if (t.fit) {
        j["points"] = t.fit->points;
        j["slope_ols"] = t.fit->slope;
        j["slope_mean"] = t.fit->mean;
        j["slope_sd"] = t.fit->sd;
        j["slope_ci95"] = {t.fit->low, t.fit->high};
        j["resamples"] = t.fit->resamples_used;
        j["significant"] = t.fit->significant();
      } else {
        j["note"] = t.note;
      }
      doc["trends"].push_back(j);
    }
    out << doc.dump(2) << "\n";
    return;
  }
  const char* sep = format == OutputFormat::csv ? "," : "  ";
  if (format == OutputFormat::csv)
    out << "input,log10_input,output,points,slope_ols,slope_mean,slope_sd,ci95_low,ci95_high,significant\n";
  else
    out << "bootstrap slopes over " << runs << " run(s) (per decade of the input where log10)\n";
  char buffer[256];
  for (const auto& t : trends) {
    const std::string input = t.log10_input ? "log10(" + t.input + ")" : t.input;
    if (format == OutputFormat::csv) {
      out << t.input << sep << (t.log10_input ? 1 : 0) << sep << t.output << sep;
      if (t.fit)
        out << t.fit->points << sep << nlohmann::json(t.fit->slope).dump() << sep << nlohmann::json(t.fit->mean).dump()
            << sep << nlohmann::json(t.fit->sd).dump() << sep << nlohmann::json(t.fit->low).dump() << sep
            << nlohmann::json(t.fit->high).dump() << sep << (t.fit->significant() ? 1 : 0) << "\n";
      else
        out << "0,,,,,,\n";
      continue;
    }
    if (!t.fit) {
      std::snprintf(buffer, sizeof buffer, "  %-12s vs %-24s  no fit: %s\n", t.output.c_str(), input.c_str(),
                    t.note.c_str());
    } else {
      std::snprintf(buffer, sizeof buffer, "  %-12s vs %-24s  slope %+.4g +- %.3g  (95%%: %+.3g .. %+.3g, n=%zu)  %s\n",
                    t.output.c_str(), input.c_str(), t.fit->mean, t.fit->sd, t.fit->low, t.fit->high, t.fit->points,
                    t.fit->significant() ? "significant" : "not significant");
    }
    out << buffer;
  }
}

}  // namespace deflect::campaign
