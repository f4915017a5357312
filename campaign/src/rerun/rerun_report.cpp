// `deflect campaign rerun-report`: each re-run beside its original, and the shift of ΔV between
// them (mean ± sample standard deviation over the pairs).
#include "deflect/campaign/rerun.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <iomanip>
#include <map>
#include <ostream>
#include <stdexcept>

namespace deflect::campaign {

namespace {

using nlohmann::ordered_json;

ordered_json number_or_null(const std::optional<double>& v) { return v ? ordered_json(*v) : ordered_json(); }

std::string short_number(const std::optional<double>& v) {
  if (!v) return "-";
  char buffer[32];
  std::snprintf(buffer, sizeof buffer, "%.5g", *v);
  return buffer;
}

std::optional<double> stderr_of(const QueryRow& row) {
  return row.metrics && row.delta_v_extrapolated ? row.metrics->delta_v_inf_stderr_m_s : std::nullopt;
}

ordered_json pair_columns(const RerunPair& p, const std::vector<std::string>& axes) {
  ordered_json c;
  c["rerun_id"] = p.rerun.run.id;
  c["original_id"] = p.original.run.id;
  for (const auto& axis : axes) {
    const auto it = p.original.run.parameters.find(axis);
    c[axis] = it == p.original.run.parameters.end() ? ordered_json() : ordered_json(it->second);
  }
  c["original_state"] = db::to_string(p.original.run.state);
  c["original_delta_v_m_s"] = number_or_null(p.original.delta_v_m_s);
  c["original_delta_v_stderr_m_s"] = number_or_null(stderr_of(p.original));
  c["rerun_state"] = db::to_string(p.rerun.run.state);
  c["rerun_delta_v_m_s"] = number_or_null(p.rerun.delta_v_m_s);
  c["rerun_delta_v_stderr_m_s"] = number_or_null(stderr_of(p.rerun));
  c["shift_m_s"] = number_or_null(p.shift_m_s());
  c["original_beta"] = number_or_null(p.original.beta);
  c["rerun_beta"] = number_or_null(p.rerun.beta);
  return c;
}

bool ended(db::RunState s) { return db::is_final(s) || s == db::RunState::failed; }

}  // namespace

std::optional<double> RerunPair::shift_m_s() const {
  if (!original.delta_v_m_s || !rerun.delta_v_m_s || !db::is_final(rerun.run.state)) return std::nullopt;
  return *rerun.delta_v_m_s - *original.delta_v_m_s;
}

RerunComparison compare_rerun(const db::Store& store, const std::string& campaign_name, const std::string& phase_name) {
  RerunComparison out;
  out.campaign = select_campaign(store, campaign_name);
  std::string rerun_phases;
  bool found = false;
  for (const auto& phase : store.phases(out.campaign.id)) {
    if (!phase.is_rerun()) continue;
    rerun_phases += (rerun_phases.empty() ? "" : ", ") + phase.name;
    if (phase.name == phase_name) {
      out.phase = phase;
      found = true;
    }
  }
  if (!found)
    throw std::invalid_argument("--phase: campaign '" + out.campaign.name + "' has no re-run phase '" + phase_name +
                                "' (" + (rerun_phases.empty() ? "it has none; plan one with `deflect campaign rerun`"
                                                              : "its re-run phases: " + rerun_phases) + ")");
  std::map<std::int64_t, QueryRow> by_id;
  for (auto& row : load_rows(store, out.campaign)) by_id.emplace(row.run.id, std::move(row));
  double sum = 0.0, sum_sq = 0.0;
  for (const auto& [id, row] : by_id) {
    if (!row.rerun || row.phase != phase_name || !row.run.rerun_of) continue;
    RerunPair pair{by_id.at(*row.run.rerun_of), row};
    if (!ended(row.run.state)) ++out.pending;
    // The one success rule (outcome.hpp), as query and status apply it.
    if (pair.original.success) ++out.originals_in_window;
    if (pair.rerun.success) ++out.reruns_in_window;
    if (const auto shift = pair.shift_m_s()) {
      ++out.compared;
      sum += *shift;
      sum_sq += *shift * *shift;
    }
    out.pairs.push_back(std::move(pair));
  }
  if (out.compared > 0) {
    const double n = static_cast<double>(out.compared);
    out.mean_shift_m_s = sum / n;
    if (out.compared > 1) out.sd_shift_m_s = std::sqrt(std::max(0.0, (sum_sq - n * *out.mean_shift_m_s * *out.mean_shift_m_s) / (n - 1.0)));
  }
  return out;
}

void write_rerun_comparison(std::ostream& out, const RerunComparison& c, OutputFormat format) {
  const auto& axes = c.campaign.axis_names;
  if (format == OutputFormat::json) {
    ordered_json doc;
    doc["campaign"] = c.campaign.name;
    doc["phase"] = c.phase.name;
    doc["overrides"] = ordered_json::parse(c.phase.rerun_overrides->dump());
    doc["pairs"] = ordered_json::array();
    for (const auto& p : c.pairs) doc["pairs"].push_back(pair_columns(p, axes));
    doc["summary"] = {{"pairs", c.pairs.size()},
                      {"compared", c.compared},
                      {"pending", c.pending},
                      {"mean_shift_m_s", number_or_null(c.mean_shift_m_s)},
                      {"sd_shift_m_s", number_or_null(c.sd_shift_m_s)},
                      {"originals_in_window", c.originals_in_window},
                      {"reruns_in_window", c.reruns_in_window}};
    out << doc.dump(2) << "\n";
    return;
  }
  if (format == OutputFormat::csv) {
    bool first = true;
    const auto header = pair_columns(RerunPair{}, axes);  // items() of a temporary would dangle
    for (const auto& [key, value] : header.items()) {
      (void)value;
      out << (first ? "" : ",") << key;
      first = false;
    }
    out << "\n";
    for (const auto& p : c.pairs) {
      const auto columns = pair_columns(p, axes);
      first = true;
      for (const auto& [key, value] : columns.items()) {
        out << (first ? "" : ",") << (value.is_null() ? std::string() : value.is_string() ? value.get<std::string>() : value.dump());
        first = false;
      }
      out << "\n";
    }
    return;
  }
  out << "campaign " << c.campaign.name << ", re-run phase '" << c.phase.name << "':";
  for (const auto& o : overrides_from_json(*c.phase.rerun_overrides)) out << " " << o.pointer << " = " << o.value.dump();
  out << "\n";
  std::vector<std::string> header{"rerun", "of"};
  header.insert(header.end(), axes.begin(), axes.end());
  for (const char* name : {"orig_state", "orig_dV_m_s", "+-", "rerun_state", "rerun_dV_m_s", "+-", "shift_m_s"})
    header.emplace_back(name);
  std::vector<std::vector<std::string>> body;
  for (const auto& p : c.pairs) {
    std::vector<std::string> row{std::to_string(p.rerun.run.id), std::to_string(p.original.run.id)};
    for (const auto& axis : axes) row.push_back(short_number(p.original.run.parameters.at(axis)));
    row.insert(row.end(), {db::to_string(p.original.run.state), short_number(p.original.delta_v_m_s),
                           short_number(stderr_of(p.original)), db::to_string(p.rerun.run.state),
                           short_number(p.rerun.delta_v_m_s), short_number(stderr_of(p.rerun)),
                           short_number(p.shift_m_s())});
    body.push_back(std::move(row));
  }
  std::vector<std::size_t> width(header.size());
  for (std::size_t j = 0; j < header.size(); ++j) width[j] = header[j].size();
  for (const auto& row : body)
    for (std::size_t j = 0; j < row.size(); ++j) width[j] = std::max(width[j], row[j].size());
  const auto line = [&](const std::vector<std::string>& row) {
    for (std::size_t j = 0; j < row.size(); ++j) out << (j ? "  " : "") << std::setw(static_cast<int>(width[j])) << row[j];
    out << "\n";
  };
  line(header);
  for (const auto& row : body) line(row);
  out << "shift (re-run dV - original dV): ";
  if (c.mean_shift_m_s)
    out << "mean " << short_number(c.mean_shift_m_s) << " m/s, sd " << short_number(c.sd_shift_m_s) << " m/s over "
        << c.compared << " pair(s)";
  else
    out << "no pair ended yet";
  out << "; in the target window: " << c.originals_in_window << " original(s), " << c.reruns_in_window
      << " re-run(s)";
  if (c.pending > 0) out << "; " << c.pending << " re-run(s) not ended (deflect campaign run)";
  out << "\n(dV is dV_inf where extrapolated, else the value at the end; originals stopped early carry the "
         "extrapolation that stopped them)\n";
}

}  // namespace deflect::campaign
