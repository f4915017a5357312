// The report's slice pictures: for the truth run (when the report is told where it is), the
// best-matching run and any runs asked for with --runs, the slices of campaign/slice.hpp at up to
// `slice_times` snapshot times, four fields each. The SVG goes into the page as static markup.
#include "deflect/campaign/report.hpp"
#include "deflect/campaign/slice.hpp"

#include <cmath>
#include <filesystem>
#include <limits>

namespace deflect::campaign {

namespace {

namespace fs = std::filesystem;

const std::vector<std::string> slice_fields{"damage", "porosity", "speed", "ejecta"};

// At most `count` of n snapshots, evenly spread, the first and the last included.
std::vector<std::size_t> spread(std::size_t n, int count) {
  std::vector<std::size_t> out;
  const auto m = static_cast<std::size_t>(std::max(1, count));
  if (n <= m) {
    for (std::size_t k = 0; k < n; ++k) out.push_back(k);
  } else if (m == 1) {
    out.push_back(n - 1);
  } else {
    for (std::size_t k = 0; k < m; ++k) out.push_back((k * (n - 1) + (m - 1) / 2) / (m - 1));
  }
  return out;
}

nlohmann::json run_slices(const std::string& label, const std::string& run_dir, const nlohmann::json& run_id,
                          const ReportOptions& options) {
  nlohmann::json entry = {{"label", label}, {"run_id", run_id}, {"run_dir", run_dir},
                          {"notes", nlohmann::json::array()}, {"pictures", nlohmann::json::array()}};
  const auto snapshots = list_snapshots(run_dir);
  if (snapshots.empty()) {
    entry["notes"].push_back("no snapshots in " + run_dir + "/snapshots (campaign/snapshots \"none\", or the run has not written one)");
    return entry;
  }
  try {
    const SlicePlane plane = slice_plane(run_dir);
    entry["plane_from"] = plane.source;
    const auto first = solver::output::read_snapshot(snapshots.front().h5_path);
    const SliceFrame frame = slice_frame(first, plane);
    for (const auto k : spread(snapshots.size(), options.slice_times)) {
      const auto snapshot = k == 0 ? first : solver::output::read_snapshot(snapshots[k].h5_path);
      for (const auto& field : slice_fields) {
        SliceOptions slice;
        slice.field = field;
        slice.title = label;
        slice.max_marks = options.slice_max_marks;
        slice.plot_px = 220;
        slice.standalone = false;
        try {
          const auto picture = render_slice(snapshot, plane, frame, slice);
          entry["pictures"].push_back({{"field", field}, {"time_s", picture.time_s}, {"svg", picture.svg},
                                       {"marks", picture.marks}, {"slab_particles", picture.slab_particles}});
        } catch (const std::invalid_argument& e) {
          entry["notes"].push_back(field + ": " + e.what());
        }
      }
    }
  } catch (const std::exception& e) {
    entry["notes"].push_back(std::string("no slices: ") + e.what());
  }
  return entry;
}

std::string run_dir_of(const db::Store& store, const db::RunRecord& run) {
  const fs::path dir(run.run_dir);
  return dir.is_absolute() ? dir.string() : (fs::absolute(store.path()).parent_path() / dir).string();
}

}  // namespace

nlohmann::json report_slices(const db::Store& store, const nlohmann::json& data, const ReportOptions& options) {
  nlohmann::json out = nlohmann::json::array();
  if (options.slice_times <= 0) return out;
  if (!options.truth_run_dir.empty()) out.push_back(run_slices("truth run", options.truth_run_dir, nullptr, options));

  // The best match: the successful run nearest the target; without one, the finished run nearest it.
  const auto& campaign = data.at("campaign");
  const auto target = campaign.at("target_delta_v_m_s");
  std::int64_t best = -1;
  bool best_successful = false;
  double best_miss = std::numeric_limits<double>::infinity();
  if (target.is_number()) {
    for (const auto& run : data.at("runs")) {
      if (run.at("state") != "finished" || !run.at("delta_v_best_m_s").is_number()) continue;
      const bool successful = run.at("successful").get<bool>();
      const double miss = std::abs(run.at("delta_v_best_m_s").get<double>() - target.get<double>());
      if ((successful && !best_successful) || (successful == best_successful && miss < best_miss)) {
        best = run.at("id").get<std::int64_t>();
        best_successful = successful;
        best_miss = miss;
      }
    }
  }
  const auto campaign_id = campaign.at("id").get<std::int64_t>();
  if (best >= 0) {
    const auto run = store.run(best);
    out.push_back(run_slices((best_successful ? "best successful run " : "closest run (none successful) ") +
                                 std::to_string(best),
                             run_dir_of(store, run), best, options));
  }
  for (const auto id : options.slice_runs) {
    db::RunRecord run;
    try {
      run = store.run(id);
    } catch (const std::exception&) {
      throw std::invalid_argument("--runs: no run " + std::to_string(id) + " in " + store.path());
    }
    if (run.campaign_id != campaign_id)
      throw std::invalid_argument("--runs: run " + std::to_string(id) + " belongs to another campaign of " + store.path());
    out.push_back(run_slices("run " + std::to_string(id), run_dir_of(store, run), id, options));
  }
  return out;
}

}  // namespace deflect::campaign
