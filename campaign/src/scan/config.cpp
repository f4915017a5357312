// Reading and checking a campaign config (docs/campaign.md). Every error names the file, the
// JSON pointer and what is allowed, through solver::ConfigSection.
#include "deflect/campaign/config.hpp"

#include "deflect/campaign/launch_slurm.hpp"

#include "deflect/sampling/designs.hpp"
#include "deflect/sampling/random.hpp"
#include "deflect/solver/config.hpp"

#include <algorithm>
#include <climits>
#include <cmath>
#include <filesystem>
#include <set>

namespace deflect::campaign {

namespace {

using solver::ConfigError;
using solver::ConfigSection;
namespace fs = std::filesystem;

std::string join(const std::vector<std::string>& names) {
  std::string out;
  for (const auto& n : names) out += (out.empty() ? "" : ", ") + n;
  return out;
}

// The phases of configs/paper/search_spaces.json write axes as an object keyed by name; the
// sampling library reads an array (its order is the unit-cube order). Both are accepted; object
// axes take the campaign's axis order (or, for the first phase, the keys' sorted order).
nlohmann::json axes_as_array(const nlohmann::json& axes, const std::vector<std::string>& order, const std::string& file,
                             const std::string& pointer) {
  if (axes.is_array()) return axes;
  if (!axes.is_object() || axes.empty()) {
    throw ConfigError(file + ": " + pointer + ": expected a non-empty array or object of axes");
  }
  std::vector<std::string> names;
  for (const auto& [name, value] : axes.items()) names.push_back(name);
  if (!order.empty()) {
    std::stable_sort(names.begin(), names.end(), [&](const std::string& a, const std::string& b) {
      const auto ia = std::find(order.begin(), order.end(), a) - order.begin();
      const auto ib = std::find(order.begin(), order.end(), b) - order.begin();
      return ia < ib;
    });
  }
  nlohmann::json array = nlohmann::json::array();
  for (const auto& name : names) {
    const auto& value = axes.at(name);
    if (!value.is_object()) throw ConfigError(file + ": " + pointer + "/" + name + ": expected an object {min, max, scale}");
    nlohmann::json axis = value;
    axis["name"] = name;
    array.push_back(axis);
  }
  return array;
}

PhaseConfig read_phase(ConfigSection section, const std::vector<std::string>& axis_order, bool first) {
  PhaseConfig phase;
  phase.name = section.text("name", "");
  if (phase.name.empty()) section.fail("name", "a non-empty string");
  const std::string ptr = section.pointer();
  nlohmann::json space_json = {{"axes", axes_as_array(section.raw("axes"), axis_order, section.file(), ptr + "/axes")}};
  const auto& constraints = section.raw("constraints");
  space_json["constraints"] = constraints.is_null() ? nlohmann::json::array() : constraints;
  try {
    phase.space = sampling::space_from_json(space_json);
  } catch (const std::exception& e) {
    throw ConfigError(section.file() + ": " + ptr + ": " + e.what());
  }
  phase.space_json = sampling::space_to_json(phase.space);
  // A constraint set that leaves a sliver only shows when one samples it.
  try {
    sampling::Rng probe(0);
    std::vector<double> point(phase.space.dimension());
    sampling::draw_unit_point(phase.space, probe, point);
  } catch (const std::exception& e) {
    throw ConfigError(section.file() + ": " + ptr + "/constraints: the constraints leave (almost) no volume: " + e.what());
  }
  phase.scans = static_cast<int>(section.integer("scans", 1, 1, 10'000));
  phase.first_scan_runs = static_cast<int>(section.integer("first_scan_runs", 0, 0, 100'000));
  if (first && phase.first_scan_runs == 0) {
    section.fail("first_scan_runs", "an integer in [2, 100000] for the first phase (the surrogate needs runs to learn from)");
  }
  if (phase.first_scan_runs == 1) section.fail("first_scan_runs", "0 or an integer in [2, 100000]");
  phase.first_scan_design = section.choice("first_scan_design", "random", {"random", "latin_hypercube"});
  auto batch = section.section("batch");
  phase.batch_min = static_cast<int>(batch.integer("min", 3, 1, 10'000));
  phase.batch_max = static_cast<int>(batch.integer("max", 16, 1, 10'000));
  if (phase.batch_max < phase.batch_min) {
    batch.fail("max", "an integer >= batch/min (" + std::to_string(phase.batch_min) + ")");
  }
  batch.finish();
  phase.candidates = static_cast<int>(section.integer("candidates", 10'000, 1, 10'000'000));
  phase.picks = section.choice("picks", "spread", {"spread", "edges", "edge_steps"});
  if (first && phase.picks != "spread") section.fail("picks", "\"spread\" in the first phase (edges need a surrogate trained on a search)");
  phase.edge_step = section.number("edge_step", 0.05, 1e-6, 1.0);
  phase.edge_tolerance = section.number("edge_tolerance", 0.01, 1e-9, 1.0);
  phase.max_candidate_draws =
      static_cast<int>(section.integer("max_candidate_draws", std::max(1'000'000, phase.candidates), 1, 1'000'000'000));
  if (phase.max_candidate_draws < phase.candidates) {
    section.fail("max_candidate_draws", "an integer >= candidates (" + std::to_string(phase.candidates) + ")");
  }
  section.finish();
  return phase;
}

SurrogateConfig read_surrogate(ConfigSection section) {
  SurrogateConfig s;
  s.model = section.choice("model", "tree", {"tree", "forest"});
  s.max_depth = static_cast<int>(section.integer("max_depth", 34, 0, 1000));
  s.min_samples_leaf = static_cast<int>(section.integer("min_samples_leaf", 1, 1, 100'000));
  s.trees = static_cast<int>(section.integer("trees", 100, 1, 10'000));
  s.spread_multiplier = section.number("spread_multiplier", 0.0, 0.0, 100.0);
  section.finish();
  return s;
}

EarlyStopConfig read_early_stop(ConfigSection section) {
  EarlyStopConfig e;
  e.enabled = section.boolean("enabled", true);
  e.margin_sigma = section.number("margin_sigma", 3.0, 0.0, 100.0);
  e.min_simulated_time_s = section.number("min_simulated_time_s", 0.0, 0.0, 1e12);
  e.check_every_rows = static_cast<int>(section.integer("check_every_rows", 4, 1, 1'000'000));
  e.min_rows = static_cast<int>(section.integer("min_rows", 8, 4, 1'000'000));
  e.calibrated = section.boolean("calibrated", true);
  e.calibration_min_runs = static_cast<int>(section.integer("calibration_min_runs", 8, 2, 1'000'000));
  e.calibration_widening = section.number("calibration_widening", 0.5, 0.0, 100.0);
  e.learn_within_scan = section.boolean("learn_within_scan", true);
  e.sigma_fallback = section.boolean("sigma_fallback", false);
  section.finish();
  return e;
}

std::vector<std::string> read_string_array(ConfigSection& section, const std::string& key,
                                           const std::vector<std::string>& fallback) {
  const auto& value = section.raw(key);
  if (value.is_null()) return fallback;
  if (!value.is_array()) section.fail(key, "an array of strings");
  std::vector<std::string> out;
  for (const auto& item : value) {
    if (!item.is_string()) section.fail(key, "an array of strings");
    out.push_back(item.get<std::string>());
  }
  return out;
}

LauncherConfig read_launcher(ConfigSection section) {
  LauncherConfig l;
  l.kind = section.choice("kind", "local", {"inprocess", "local", "slurm"});
  l.cores = static_cast<int>(section.integer("cores", 1, 1, 1'000'000));
  l.ranks_per_run = static_cast<int>(section.integer("ranks_per_run", 1, 1, 1'000'000));
  l.threads_per_rank = static_cast<int>(section.integer("threads_per_rank", 1, 1, 4096));
  l.isolated_singletons = section.boolean("isolated_singletons", true);
  l.solver.command = read_string_array(section, "command", {});
  l.solver.mpi_prefix = read_string_array(section, "mpirun", l.solver.mpi_prefix);
  const auto& slurm = section.raw("slurm");
  if (!slurm.is_null() && !slurm.is_object()) section.fail("slurm", "a JSON object");
  if (slurm.is_object()) {
    l.slurm = slurm;
    (void)slurm_settings_from_json(slurm, section.file(), section.pointer() + "/slurm");  // refuse bad keys now
  }
  section.finish();
  return l;
}

// A string of the template naming an existing file relative to the config's folder is made
// absolute, because run.json lives in the run folder, not beside the config.
void resolve_relative_files(nlohmann::json& node, const fs::path& base_dir) {
  if (node.is_object() || node.is_array()) {
    for (auto& child : node) resolve_relative_files(child, base_dir);
    return;
  }
  if (!node.is_string()) return;
  const std::string text = node.get<std::string>();
  if (text.empty() || text.size() > 4096) return;
  const fs::path path(text);
  if (path.is_absolute()) return;
  std::error_code ec;
  const fs::path candidate = base_dir / path;
  if (fs::is_regular_file(candidate, ec)) node = fs::absolute(candidate, ec).lexically_normal().string();
}

std::vector<Binding> read_bindings(ConfigSection& campaign, const nlohmann::json& run_template) {
  const auto& value = campaign.raw("bindings");
  const std::string ptr = campaign.pointer() + "/bindings";
  if (!value.is_array() || value.empty()) campaign.fail("bindings", "a non-empty array of {axis, pointer, transform}");
  std::vector<Binding> bindings;
  for (std::size_t i = 0; i < value.size(); ++i) {
    ConfigSection item(value[i], campaign.file(), ptr + "/" + std::to_string(i));
    Binding b;
    b.axis = item.text("axis", "");
    if (b.axis.empty()) item.fail("axis", "the name of a search axis");
    b.pointer = item.text("pointer", "");
    b.negate = item.choice("transform", "identity", {"identity", "negate"}) == "negate";
    item.finish();
    nlohmann::json::json_pointer pointer;
    try {
      pointer = nlohmann::json::json_pointer(b.pointer);
    } catch (const std::exception&) {
      item.fail("pointer", "a JSON pointer such as \"/target/material/strength/Y_s0_Pa\"");
    }
    if (b.pointer.empty()) item.fail("pointer", "a JSON pointer into the run template");
    if (b.pointer.rfind("/campaign", 0) == 0) item.fail("pointer", "a pointer into the run template, not into /campaign");
    // The value is replaced, so its parent object must exist in the template.
    const auto parent = pointer.parent_pointer();
    if (!run_template.contains(parent) || !run_template.at(parent).is_object()) {
      item.fail("pointer", "a pointer whose parent " + parent.to_string() + " is an object of the run template");
    }
    if (run_template.contains(pointer) && !run_template.at(pointer).is_number() && !run_template.at(pointer).is_null()) {
      item.fail("pointer", "a pointer to a number of the run template (found " +
                               std::string(run_template.at(pointer).type_name()) + ")");
    }
    for (const auto& other : bindings) {
      if (other.axis == b.axis) item.fail("axis", "an axis bound only once ('" + b.axis + "' is bound twice)");
      if (other.pointer == b.pointer) item.fail("pointer", "a pointer bound only once");
    }
    bindings.push_back(b);
  }
  return bindings;
}

// "snapshots": what each run keeps to be looked at (docs/campaign.md). Written into the template's
// controls, so every run, a demo's truth run and a re-run alike, writes the same snapshots.
void apply_snapshot_choice(ConfigSection& campaign, CampaignConfig& config) {
  if (config.snapshots.empty()) return;  // the template's own controls/snapshot_interval_s stand
  const char* allowed = "\"none\", \"final\" or \"every N\" (a snapshot every N history samples, N >= 1)";
  auto& controls = config.run_template["controls"];
  if (!controls.is_object()) campaign.fail("snapshots", std::string(allowed) + " with a /controls object in the run template");
  double interval = 0.0;
  if (config.snapshots == "none") {
    interval = 0.0;
  } else if (config.snapshots == "final") {
    // The run loop writes the initial state (t = 0) and, with an interval of t_end, the final one.
    interval = config.run_template.at(nlohmann::json::json_pointer(config.t_end_pointer)).get<double>();
  } else if (config.snapshots.rfind("every ", 0) == 0) {
    const std::string count = config.snapshots.substr(6);
    long n = 0;
    std::size_t used = 0;
    try {
      n = std::stol(count, &used);
    } catch (const std::exception&) {
      used = 0;
    }
    if (used == 0 || used != count.size() || n < 1 || n > 1'000'000) campaign.fail("snapshots", allowed);
    const double history = controls.value("history_interval_s", 0.0);
    if (!(history > 0.0))
      campaign.fail("snapshots", std::string(allowed) + "; \"every N\" needs /controls/history_interval_s > 0");
    // Snapshot k then falls on the step of history sample k·N (the loop's due() rule is the same).
    interval = static_cast<double>(n) * history;
  } else {
    campaign.fail("snapshots", allowed);
  }
  controls["snapshot_interval_s"] = interval;
}

}  // namespace

CampaignConfig campaign_config_from_json(const nlohmann::json& document, const std::string& file) {
  if (!document.is_object()) throw ConfigError(file + ": /: expected a JSON object (a run spec with a \"campaign\" section)");
  if (!document.contains("campaign")) throw ConfigError(file + ": /campaign: expected a campaign section (see docs/campaign.md)");
  CampaignConfig config;
  config.file = file;
  config.base_dir = fs::absolute(fs::path(file)).parent_path().string();
  config.run_template = document;
  config.run_template.erase("campaign");
  resolve_relative_files(config.run_template, config.base_dir);

  ConfigSection campaign(document.at("campaign"), file, "/campaign");
  config.name = campaign.text("name", fs::path(file).stem().string());
  if (config.name.empty()) campaign.fail("name", "a non-empty string");
  config.seed = static_cast<std::uint64_t>(campaign.integer("seed", 1, 0, LONG_MAX));

  auto target = campaign.section("target");
  config.target_delta_v_m_s = target.number("delta_v_m_s", -1e6, 1e6);
  config.tolerance_m_s = target.number("tolerance_m_s", 0.0, 1e6, false);
  target.finish();

  config.bindings = read_bindings(campaign, config.run_template);

  const auto& phases = campaign.raw("phases");
  if (!phases.is_array() || phases.empty()) campaign.fail("phases", "a non-empty array of phases");
  std::set<std::string> phase_names;
  for (std::size_t i = 0; i < phases.size(); ++i) {
    const std::string ptr = "/campaign/phases/" + std::to_string(i);
    PhaseConfig phase = read_phase(ConfigSection(phases[i], file, ptr), config.axis_names, i == 0);
    phase.source = phases[i];
    std::vector<std::string> names;
    for (const auto& axis : phase.space.axes()) names.push_back(axis.name);
    if (i == 0) {
      config.axis_names = names;
    } else if (names != config.axis_names) {
      throw ConfigError(file + ": " + ptr + "/axes: expected the axes of phase 0 in its order (" + join(config.axis_names) +
                        "), got " + join(names));
    }
    if (!phase_names.insert(phase.name).second) {
      throw ConfigError(file + ": " + ptr + "/name: expected a name no other phase has, got \"" + phase.name + "\"");
    }
    config.phases.push_back(std::move(phase));
  }
  for (std::size_t i = 0; i < config.bindings.size(); ++i) {
    const auto& b = config.bindings[i];
    if (std::find(config.axis_names.begin(), config.axis_names.end(), b.axis) == config.axis_names.end()) {
      throw ConfigError(file + ": /campaign/bindings/" + std::to_string(i) + "/axis: expected one of the axes (" +
                        join(config.axis_names) + "), got \"" + b.axis + "\"");
    }
  }

  for (const auto& axis : config.axis_names) {
    const bool bound = std::any_of(config.bindings.begin(), config.bindings.end(),
                                   [&](const Binding& b) { return b.axis == axis; });
    if (!bound) throw ConfigError(file + ": /campaign/bindings: expected a binding for every axis; '" + axis + "' has none");
  }
  config.surrogate = read_surrogate(campaign.section("surrogate"));
  config.early_stop = read_early_stop(campaign.section("early_stop"));
  config.max_attempts = static_cast<int>(campaign.integer("max_attempts", 3, 1, 100));
  config.max_runs = static_cast<int>(campaign.integer("max_runs", 0, 0, 10'000'000));
  config.poll_interval_s = campaign.number("poll_interval_s", 1.0, 0.001, 3600.0);
  config.overlap_scans = campaign.boolean("overlap_scans", true);
  config.runs_dir = campaign.text("runs_dir", "");
  config.t_end_pointer = campaign.text("t_end_pointer", "/controls/t_end_s");
  try {
    const nlohmann::json::json_pointer pointer(config.t_end_pointer);
    if (!config.run_template.contains(pointer) || !config.run_template.at(pointer).is_number()) {
      campaign.fail("t_end_pointer", "a pointer to the simulated end time [s] (a number) in the run template");
    }
  } catch (const nlohmann::json::exception&) {
    campaign.fail("t_end_pointer", "a JSON pointer to the simulated end time [s] in the run template");
  }
  config.launcher = read_launcher(campaign.section("launcher"));
  config.snapshots = campaign.text("snapshots", "");
  apply_snapshot_choice(campaign, config);
  campaign.finish();
  return config;
}

CampaignConfig load_campaign_config(const std::string& path) {
  return campaign_config_from_json(solver::read_json_file(path), path);
}

nlohmann::json make_run_spec(const CampaignConfig& config, const std::vector<double>& parameters) {
  if (parameters.size() != config.axis_names.size()) {
    throw std::invalid_argument("make_run_spec: " + std::to_string(parameters.size()) + " parameters for " +
                                std::to_string(config.axis_names.size()) + " axes");
  }
  nlohmann::json spec = config.run_template;
  for (const auto& binding : config.bindings) {
    const auto axis = static_cast<std::size_t>(
        std::find(config.axis_names.begin(), config.axis_names.end(), binding.axis) - config.axis_names.begin());
    const double value = binding.negate ? -parameters.at(axis) : parameters.at(axis);
    spec[nlohmann::json::json_pointer(binding.pointer)] = value;
  }
  return spec;
}

}  // namespace deflect::campaign
