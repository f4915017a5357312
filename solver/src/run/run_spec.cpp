#include "deflect/solver/run_spec.hpp"

#include "deflect/solver/materials/material.hpp"

#include <filesystem>
#include <limits>
#include <set>

namespace deflect::solver {

namespace {

// Sections of the run spec; everything the solver reads lives in one of them.
const std::set<std::string>& run_sections() {
  static const std::set<std::string> sections{"problem", "impactor", "target", "numerics", "controls"};
  return sections;
}

// Top-level keys that belong to other readers of the same file (a campaign config is also its template).
bool ignored_top_level_key(const std::string& key) {
  return key == "campaign" || key == "truth" || key == "description" || (!key.empty() && key[0] == '_');
}

}  // namespace

RunControls controls_from_json(ConfigSection s) {
  RunControls c;
  c.t_end_s = s.number("t_end_s", 0.0, 1e9, false);
  c.history_interval_s = s.number("history_interval_s", c.t_end_s / 200.0, 0.0, 1e9);
  c.checkpoint_interval_steps = s.integer("checkpoint_interval_steps", c.checkpoint_interval_steps, 0, 1000000000L);
  c.checkpoint_interval_wall_s = s.number("checkpoint_interval_wall_s", c.checkpoint_interval_wall_s, 0.0, 1e9);
  c.keep_checkpoints = static_cast<int>(s.integer("keep_checkpoints", c.keep_checkpoints, 1, 1000));
  c.snapshot_interval_s = s.number("snapshot_interval_s", c.snapshot_interval_s, 0.0, 1e9);
  c.max_steps = s.integer("max_steps", c.max_steps, 0, std::numeric_limits<long>::max());
  c.seed = static_cast<std::uint64_t>(s.integer("seed", static_cast<long>(c.seed), 0, std::numeric_limits<long>::max()));
  c.final_checkpoint = s.boolean("final_checkpoint", c.final_checkpoint);
  s.finish();
  return c;
}

nlohmann::json to_json(const RunControls& c) {
  return {{"t_end_s", c.t_end_s},
          {"history_interval_s", c.history_interval_s},
          {"checkpoint_interval_steps", c.checkpoint_interval_steps},
          {"checkpoint_interval_wall_s", c.checkpoint_interval_wall_s},
          {"keep_checkpoints", c.keep_checkpoints},
          {"snapshot_interval_s", c.snapshot_interval_s},
          {"max_steps", c.max_steps},
          {"seed", c.seed},
          {"final_checkpoint", c.final_checkpoint}};
}

nlohmann::json RunSpec::resolved() const {
  nlohmann::json out = document;
  out["numerics"] = to_json(numerics);
  out["controls"] = to_json(controls);
  return out;
}

RunSpec run_spec_from_json(const nlohmann::json& document, const std::string& path, const std::string& base_dir) {
  if (!document.is_object()) throw ConfigError(path + ": /: expected a JSON object (a run spec)");
  RunSpec spec;
  spec.path = path;
  spec.base_dir = base_dir;
  spec.document = document;
  for (const auto& [key, value] : document.items()) {
    if (ignored_top_level_key(key) || run_sections().count(key)) continue;
    throw ConfigError(path + ": /" + key +
                      ": unknown key (expected problem, impactor, target, numerics, controls; ignored: campaign, "
                      "truth, description, _*)");
  }
  for (const char* required : {"problem", "controls"})
    if (!spec.document.contains(required))
      throw ConfigError(path + ": /" + required + ": expected an object (required section)");
  ConfigSection root(spec.document, path, "");
  spec.controls = controls_from_json(root.section("controls"));
  // controls/seed is the flaw seed of every damage block that does not name its own, written into the
  // spec so run.json states the seed each material used.
  for (const char* body : {"target", "impactor"}) {
    const auto found = spec.document.find(body);
    if (found == spec.document.end() || !found->is_object()) continue;
    const auto material = found->find("material");
    if (material == found->end() || !material->is_object()) continue;
    const auto damage = material->find("damage");
    if (damage == material->end() || !damage->is_object() || damage->contains("seed")) continue;
    const auto model = damage->find("model");
    if (model != damage->end() && model->is_string() && model->get<std::string>() != "none")
      (*damage)["seed"] = spec.controls.seed;
  }
  spec.numerics = numerics_from_json(root.section("numerics"));
  return spec;
}

void check_run_spec_without_setup(const nlohmann::json& document, const std::string& path, const std::string& base_dir) {
  const RunSpec spec = run_spec_from_json(document, path, base_dir);
  for (const char* body : {"target", "impactor"}) {
    const auto found = spec.document.find(body);
    if (found == spec.document.end() || !found->is_object()) continue;
    const auto material = found->find("material");
    if (material == found->end() || !material->is_object()) continue;
    (void)material_from_json(ConfigSection(*material, path, std::string("/") + body + "/material"));
  }
}

RunSpec load_run_spec(const std::string& path) {
  const nlohmann::json document = read_json_file(path);
  const std::string base = std::filesystem::absolute(path).parent_path().string();
  return run_spec_from_json(document, path, base);
}

std::string restart_spec_difference(const nlohmann::json& checkpoint_spec, const nlohmann::json& resolved,
                                    const std::string& checkpoint) {
  nlohmann::json stored = checkpoint_spec.is_object() ? checkpoint_spec : nlohmann::json::object();
  if (stored.contains("numerics")) {
    ConfigSection root(stored, checkpoint, "");
    stored["numerics"] = to_json(numerics_from_json(root.section("numerics")));
  }
  for (const char* section : {"problem", "impactor", "target", "numerics"}) {
    const auto& before = stored.contains(section) ? stored[section] : nlohmann::json();
    const auto& now = resolved.contains(section) ? resolved[section] : nlohmann::json();
    if (before == now) continue;
    const auto patch = nlohmann::json::diff(before, now);
    return std::string("/") + section + (patch.empty() ? "" : patch[0].value("path", ""));
  }
  return "";
}

}  // namespace deflect::solver
