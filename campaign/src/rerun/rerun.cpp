// `deflect campaign rerun`: overrides of the run template, their validation, and the planning of
// a re-run phase in one transaction (docs/campaign.md, "Re-running with another material").
#include "deflect/campaign/rerun.hpp"

#include "deflect/campaign/campaign_faults.hpp"
#include "deflect/solver/config.hpp"
#include "deflect/solver/materials/material.hpp"

#include <algorithm>
#include <chrono>
#include <map>
#include <set>
#include <stdexcept>

namespace deflect::campaign {

namespace {

using nlohmann::json;

double unix_now_s() {
  return std::chrono::duration<double>(std::chrono::system_clock::now().time_since_epoch()).count();
}

std::string keys_of(const json& object) {
  std::string names;
  for (const auto& [key, value] : object.items()) names += (names.empty() ? "" : ", ") + key;
  return names.empty() ? "no keys" : names;
}

// The run template is the stored document without its "campaign" section.
json template_of(const json& document) {
  json out = document;
  if (out.is_object()) out.erase("campaign");
  return out;
}

void check_pointer_in_template(const json& run_template, const TemplateOverride& o) {
  const json::json_pointer pointer(o.pointer);
  if (run_template.contains(pointer)) return;
  const json::json_pointer parent = pointer.parent_pointer();
  std::string hint;
  if (run_template.contains(parent) && run_template.at(parent).is_object())
    hint = " (" + (parent.empty() ? std::string("the template") : parent.to_string()) + " has " +
           keys_of(run_template.at(parent)) + "; to add a key, set its parent object whole)";
  throw std::invalid_argument("--set " + o.pointer + ": the run template has no value at this pointer" + hint);
}

// The solver's own material reader, where the template's material is one it reads (a campaign
// over a test double may carry only the keys its model uses).
bool solver_reads_material(const json& run_template, const std::string& file) {
  const json::json_pointer pointer("/target/material");
  if (!run_template.contains(pointer)) return false;
  try {
    (void)solver::material_from_json(solver::ConfigSection(run_template.at(pointer), file, "/target/material"));
    return true;
  } catch (const std::exception&) {
    return false;
  }
}

}  // namespace

TemplateOverride parse_override(const std::string& text) {
  const auto eq = text.find('=');
  if (eq == std::string::npos)
    throw std::invalid_argument("--set '" + text + "': expected POINTER=JSON, e.g. /target/material/eos='{\"type\": "
                                "\"mie_gruneisen\", \"material\": \"granite\"}'");
  TemplateOverride o;
  o.pointer = text.substr(0, eq);
  if (o.pointer.empty() || o.pointer.front() != '/')
    throw std::invalid_argument("--set '" + text + "': '" + o.pointer +
                                "' is not a JSON pointer into the run template (it starts with '/')");
  try {
    (void)json::json_pointer(o.pointer);
  } catch (const json::exception& e) {
    throw std::invalid_argument("--set '" + text + "': '" + o.pointer + "' is not a JSON pointer (" + e.what() + ")");
  }
  const std::string value = text.substr(eq + 1);
  try {
    o.value = json::parse(value);
  } catch (const json::exception& e) {  // parse_error, and out_of_range for numbers beyond a double (1e400)
    // nlohmann's text without its "[json.exception.parse_error.101] " tag.
    std::string why = e.id == 406 ? "a number outside the range of a double" : e.what();
    if (const auto tag_end = why.find("] "); why.rfind("[json.exception", 0) == 0 && tag_end != std::string::npos)
      why.erase(0, tag_end + 2);
    throw std::invalid_argument("--set " + o.pointer + ": the value " + value + " is not JSON (" + why +
                                "); strings need their quotes, e.g. --set " + o.pointer + "='\"granite\"'");
  }
  return o;
}

json overrides_to_json(const std::vector<TemplateOverride>& overrides) {
  json out = json::array();
  for (const auto& o : overrides) out.push_back({{"pointer", o.pointer}, {"value", o.value}});
  return out;
}

std::vector<TemplateOverride> overrides_from_json(const json& overrides) {
  std::vector<TemplateOverride> out;
  if (!overrides.is_array()) return out;
  for (const auto& o : overrides) out.push_back({o.at("pointer").get<std::string>(), o.at("value")});
  return out;
}

json apply_overrides(json document, const std::vector<TemplateOverride>& overrides) {
  for (const auto& o : overrides) document[json::json_pointer(o.pointer)] = o.value;
  return document;
}

CampaignConfig rerun_config(const db::CampaignRecord& campaign, const std::vector<TemplateOverride>& overrides) {
  const CampaignConfig original = campaign_config_from_json(campaign.config, campaign.config_path);
  std::set<std::string> seen;
  for (const auto& o : overrides) {
    if (!seen.insert(o.pointer).second) throw std::invalid_argument("--set " + o.pointer + ": given twice");
    check_pointer_in_template(original.run_template, o);
    for (const auto& b : original.bindings)
      if (b.pointer == o.pointer)
        throw std::invalid_argument("--set " + o.pointer + ": this is where axis '" + b.axis +
                                    "' is written; a re-run keeps each run's parameters (re-run other runs instead)");
  }
  // The same checks `deflect campaign new` makes, on the overridden document.
  const json document = apply_overrides(campaign.config, overrides);
  CampaignConfig config = campaign_config_from_json(document, campaign.config_path);
  const json before = template_of(campaign.config);
  if (solver_reads_material(before, campaign.config_path)) {
    const json after = template_of(document);
    (void)solver::material_from_json(
        solver::ConfigSection(after.at(json::json_pointer("/target/material")), campaign.config_path, "/target/material"));
  }
  return config;
}

RerunPlan plan_rerun(const RerunRequest& request) {
  if (request.overrides.empty())
    throw std::invalid_argument("--set: give at least one POINTER=JSON override (what the re-run changes)");
  std::vector<TemplateOverride> overrides;
  for (const auto& text : request.overrides) overrides.push_back(parse_override(text));

  auto store = db::Store::open(request.db_path, db::OpenOptions{.create = false});
  const auto campaign = select_campaign(store, request.campaign);
  (void)rerun_config(campaign, overrides);  // every check before anything is written

  std::vector<std::int64_t> originals;
  if (!request.run_ids.empty()) {
    std::map<std::int64_t, db::RunRecord> by_id;
    for (auto& run : store.runs(campaign.id)) by_id.emplace(run.id, std::move(run));
    std::set<std::int64_t> chosen;
    for (const auto id : request.run_ids) {
      const auto it = by_id.find(id);
      if (it == by_id.end())
        throw std::invalid_argument("--runs: campaign '" + campaign.name + "' has no run " + std::to_string(id) +
                                    (by_id.empty() ? std::string(" (it has no runs yet)")
                                                   : " (its run ids are " + std::to_string(by_id.begin()->first) +
                                                         " to " + std::to_string(by_id.rbegin()->first) + ")"));
      if (it->second.rerun_of)
        throw std::invalid_argument("--runs: run " + std::to_string(id) + " is itself a re-run (of run " +
                                    std::to_string(*it->second.rerun_of) + "); name the original");
      chosen.insert(id);
    }
    originals.assign(chosen.begin(), chosen.end());
  } else {
    const QueryOptions options = request.selection.value_or(QueryOptions{});
    for (const auto& row : filter_rows(load_rows(store, campaign), campaign, options)) originals.push_back(row.run.id);
  }
  if (originals.empty()) throw std::invalid_argument("no runs selected to re-run (check --runs or the filters)");

  const json overrides_json = overrides_to_json(overrides);
  const auto phases = store.phases(campaign.id);
  std::string name = request.phase_name;
  if (name.empty()) {
    int k = 1;
    const auto taken = [&](const std::string& n) {
      return std::any_of(phases.begin(), phases.end(), [&](const db::PhaseRecord& p) { return p.name == n; });
    };
    for (const auto& p : phases) k += p.is_rerun() ? 1 : 0;
    while (taken("rerun-" + std::to_string(k))) ++k;
    name = "rerun-" + std::to_string(k);
  }
  RerunPlan plan;
  plan.campaign = campaign.name;
  plan.phase_name = name;
  plan.overrides = overrides_json;
  plan.originals = originals;

  // What the existing re-run phases already repeat: the same request again is a no-op (a user
  // re-typing the command after an interruption), anything else that would run a pair twice is refused.
  std::map<std::int64_t, std::int64_t> scan_of_phase;
  for (const auto& scan : store.scans(campaign.id)) scan_of_phase[scan.phase_id] = scan.id;
  for (const auto& phase : phases) {
    if (phase.name == name && !phase.is_rerun())
      throw std::invalid_argument("--phase-name '" + name + "' is a search phase of campaign '" + campaign.name +
                                  "'; choose another name");
    if (!phase.is_rerun() || !scan_of_phase.count(phase.id)) continue;
    std::map<std::int64_t, std::int64_t> rerun_of_original;
    for (const auto& run : store.runs_of_scan(scan_of_phase.at(phase.id)))
      if (run.rerun_of) rerun_of_original[*run.rerun_of] = run.id;
    const bool same_overrides = phase.rerun_overrides->dump() == overrides_json.dump();
    if (phase.name == name) {
      std::vector<std::int64_t> existing;
      for (const auto& [original, rerun] : rerun_of_original) existing.push_back(original);
      if (!same_overrides || existing != originals)
        throw std::invalid_argument("campaign '" + campaign.name + "' already has a re-run phase '" + name +
                                    "' with other runs or overrides; choose another --phase-name");
      plan.already_planned = true;
      plan.phase_id = phase.id;
      plan.scan_id = scan_of_phase.at(phase.id);
      for (const auto original : originals) plan.reruns.push_back(rerun_of_original.at(original));
      return plan;
    }
    if (!same_overrides) continue;
    for (const auto original : originals)
      if (const auto it = rerun_of_original.find(original); it != rerun_of_original.end())
        throw std::invalid_argument("run " + std::to_string(original) + " is already re-run with these overrides (run " +
                                    std::to_string(it->second) + " of phase '" + phase.name + "')");
  }

  int phase_index = 0, rerun_scans = 0;
  for (const auto& phase : phases) phase_index = std::max(phase_index, phase.index + 1);
  for (const auto& scan : store.scans(campaign.id)) rerun_scans += scan.index < 0 ? 1 : 0;
  store.in_transaction([&] {
    db::PhaseRecord phase;
    phase.campaign_id = campaign.id;
    phase.index = phase_index;
    phase.name = name;
    phase.planned_runs = static_cast<int>(originals.size());
    phase.planned_scans = 0;  // a re-run phase plans no scans of its own
    phase.config = {{"kind", "rerun"}, {"originals", originals}};
    phase.rerun_overrides = overrides_json;
    plan.phase_id = store.add_phase(phase);
    db::ScanRecord scan;
    scan.campaign_id = campaign.id;
    scan.phase_id = plan.phase_id;
    scan.index = -(rerun_scans + 1);  // negative: the search's scan indexes seed its RNGs and stay as they are
    scan.kind = "rerun";
    scan.surrogate = {{"rerun_of", originals}, {"overrides", overrides_json}};
    plan.scan_id = store.add_scan(scan);
    for (const auto original : originals) {
      db::RunRecord run;
      run.campaign_id = campaign.id;
      run.scan_id = plan.scan_id;
      run.parameters = store.run(original).parameters;
      run.rerun_of = original;
      run.planned_at_unix_s = unix_now_s();
      plan.reruns.push_back(store.add_run(run));
    }
    fault_point("rerun");  // tests: killed here, the transaction leaves nothing behind
  });
  return plan;
}

}  // namespace deflect::campaign
