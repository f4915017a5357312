// The hostile-input catalogue: bad or careless inputs to every reader and command of `deflect`, each
// checked for its exit code, a message naming the file (or option) and the place (JSON pointer, line,
// column), and that nothing under the case's folder was created, deleted or changed.
#include "hostile_input_support.hpp"

#include "deflect/campaign/campaign.hpp"

#include <catch2/catch.hpp>

#include <sqlite3.h>

#include <set>

namespace deflect::test {
namespace {

using hostile::replaced;
using hostile::write_text;
using json = nlohmann::json;

struct Case {
  std::string name;
  /// Writes the case's files under the folder and returns the arguments of `deflect`.
  std::function<std::vector<std::string>(const fs::path& dir)> prepare;
  int exit_code;
  /// Each must appear in the output; "{dir}" stands for the case's folder.
  std::vector<std::string> expected;
};

std::string str(const fs::path& p) { return p.string(); }

// --- run specs ------------------------------------------------------------------------------------

/// A solve case: demo_tiny with `spoil` applied, written to spec.json; `deflect solve spec.json --out out`.
Case spec_case(std::string name, std::function<void(json&)> spoil, std::vector<std::string> expected) {
  expected.insert(expected.begin(), "{dir}/spec.json");
  return {std::move(name),
          [spoil](const fs::path& dir) {
            auto spec = hostile::demo_tiny_spec();
            spoil(spec);
            write_json(dir / "spec.json", spec);
            return std::vector<std::string>{"solve", str(dir / "spec.json"), "--out", str(dir / "out")};
          },
          2, std::move(expected)};
}

/// A solve case whose spec is demo_tiny's text with one piece of text replaced (for what JSON values
/// cannot express: duplicate keys, number overflow, syntax errors).
Case spec_text_case(std::string name, std::string from, std::string to, std::vector<std::string> expected) {
  expected.insert(expected.begin(), "{dir}/spec.json");
  return {std::move(name),
          [from, to](const fs::path& dir) {
            write_text(dir / "spec.json", replaced(hostile::demo_tiny_spec().dump(2), from, to));
            return std::vector<std::string>{"solve", str(dir / "spec.json"), "--out", str(dir / "out")};
          },
          2, std::move(expected)};
}

/// A solve case with a raw spec file.
Case raw_spec_case(std::string name, std::string text, std::vector<std::string> expected) {
  expected.insert(expected.begin(), "{dir}/spec.json");
  return {std::move(name),
          [text](const fs::path& dir) {
            write_text(dir / "spec.json", text);
            return std::vector<std::string>{"solve", str(dir / "spec.json"), "--out", str(dir / "out")};
          },
          2, std::move(expected)};
}

/// A fresh run into a folder that already holds `file` (not deflect's): refused, the file kept.
Case run_folder_case(std::string name, std::string file, std::string content) {
  return {std::move(name),
          [file, content](const fs::path& dir) {
            write_json(dir / "spec.json", hostile::demo_tiny_spec());
            write_text(dir / "out" / file, content);
            return std::vector<std::string>{"solve", str(dir / "spec.json"), "--out", str(dir / "out")};
          },
          2, {"{dir}/out/" + file, "not a file deflect wrote"}};
}

// {"a":{"a":...1...}}: nlohmann's copy and comparison recurse, so this overflowed the stack before.
std::string nested_objects(std::size_t depth) {
  std::string text;
  for (std::size_t i = 0; i < depth; ++i) text += "{\"a\":";
  return text + "1" + std::string(depth, '}');
}

std::vector<Case> spec_cases() {
  auto set = [](std::string pointer, json value) {
    return [pointer, value](json& spec) { spec[json::json_pointer(pointer)] = value; };
  };
  auto erase = [](std::string parent, std::string key) {
    return [parent, key](json& spec) { spec[json::json_pointer(parent)].erase(key); };
  };
  const std::string v = "/impactor/velocity_m_s";
  return {
      // Impactor speed (issue: no bound on speed).
      spec_case("speed 3e9 m/s (10 c)", set(v, {0, -3e9, 0}), {v, "(0, 2.99792e+06) m/s", "Newtonian"}),
      spec_case("speed 7.2e6 m/s (0.024 c)", set(v, {0, -7.2e6, 0}), {v, "speed of light"}),
      spec_case("speed exactly 0.01 c", set(v, {0, -0.01 * 299792458.0, 0}), {v, "(0, 2.99792e+06)"}),
      spec_case("speed zero", set(v, {0, 0, 0}), {v}),
      spec_case("velocity a string", set(v, "fast"), {v, "an array of 3 numbers"}),
      spec_case("velocity of 2 components", set(v, {0, -7000}), {v, "an array of 3 numbers"}),
      spec_case("velocity with a null", set(v, {0, nullptr, 0}), {v, "finite numbers"}),
      spec_case("velocity missing", erase("/impactor", "velocity_m_s"), {v}),
      // Impactor.
      spec_case("impactor mass 0", set("/impactor/mass_kg", 0), {"/impactor/mass_kg", "(0, 1e+15]"}),
      spec_case("impactor mass negative", set("/impactor/mass_kg", -612), {"/impactor/mass_kg"}),
      spec_case("impactor density 0", set("/impactor/density_kg_m3", 0), {"/impactor/density_kg_m3"}),
      spec_case("impactor unknown key", set("/impactor/mass", 612), {"/impactor/mass", "unknown key"}),
      spec_case("impactor a string", set("/impactor", "aluminium"), {"/impactor", "object"}),
      spec_case("particles_per_radius 0", set("/impactor/particles_per_radius", 0), {"/impactor/particles_per_radius"}),
      // Controls.
      spec_case("t_end_s negative", set("/controls/t_end_s", -1), {"/controls/t_end_s", "(0, 1e+09]"}),
      spec_case("t_end_s zero", set("/controls/t_end_s", 0), {"/controls/t_end_s", "(0, 1e+09]"}),
      spec_case("t_end_s a string", set("/controls/t_end_s", "0.005"), {"/controls/t_end_s", "a number"}),
      spec_case("t_end_s missing", erase("/controls", "t_end_s"), {"/controls/t_end_s", "required"}),
      spec_case("controls missing", [](json& s) { s.erase("controls"); }, {"/controls", "required"}),
      spec_case("problem missing", [](json& s) { s.erase("problem"); }, {"/problem", "required"}),
      spec_case("controls an array", set("/controls", json::array()), {"/controls"}),
      spec_case("unknown key in controls", set("/controls/t_end", 1), {"/controls/t_end", "unknown key"}),
      spec_case("keep_checkpoints 0", set("/controls/keep_checkpoints", 0), {"/controls/keep_checkpoints", "[1, 1000]"}),
      spec_case("max_steps negative", set("/controls/max_steps", -1), {"/controls/max_steps"}),
      spec_case("history_interval_s negative", set("/controls/history_interval_s", -1), {"/controls/history_interval_s"}),
      spec_case("checkpoint_interval_steps 1.5", set("/controls/checkpoint_interval_steps", 1.5),
                {"/controls/checkpoint_interval_steps", "an integer"}),
      spec_case("seed negative", set("/controls/seed", -1), {"/controls/seed"}),
      spec_case("final_checkpoint a string", set("/controls/final_checkpoint", "yes"),
                {"/controls/final_checkpoint", "true or false"}),
      // Numerics.
      spec_case("unknown kernel", set("/numerics/kernel", "gauss"), {"/numerics/kernel", "cubic_spline"}),
      spec_case("cfl 2", set("/numerics/cfl", 2), {"/numerics/cfl", "(0, 1]"}),
      spec_case("cfl negative", set("/numerics/cfl", -0.1), {"/numerics/cfl"}),
      spec_case("unknown numerics key", set("/numerics/clf", 0.3), {"/numerics/clf", "unknown key"}),
      // Top level.
      spec_case("unknown top-level key", set("/contrls", json::object()), {"/contrls", "unknown key"}),
      // Problem and shape.
      spec_case("scale_to_long_axis_m 0", set("/problem/shape/scale_to_long_axis_m", 0),
                {"/problem/shape/scale_to_long_axis_m", "(0, 1e+12]"}),
      spec_case("scale_to_long_axis_m negative", set("/problem/shape/scale_to_long_axis_m", -12),
                {"/problem/shape/scale_to_long_axis_m"}),
      spec_case("scale_to_volume_m3 0 besides a long axis", set("/problem/shape/scale_to_volume_m3", 0),
                {"/problem/shape/scale_to_volume_m3", "(0, 1e+30]"}),
      spec_case("two scalings", set("/problem/shape/scale_factor", 2), {"/problem/shape/scale_to_volume_m3", "at most one"}),
      spec_case("shape file missing", set("/problem/shape/file", "/nonexistent/shape.obj"), {"/problem/shape/file"}),
      spec_case("shape units unknown", set("/problem/shape/units", "miles"), {"/problem/shape/units", "km, m"}),
      spec_case("problem type unknown", set("/problem/type", "crash"), {"/problem/type", "impact"}),
      spec_case("impact point off the surface", set("/problem/impact_point_m", {0, 50, 0}),
                {"/problem/impact_point_m", "outside"}),
      spec_case("orbital direction zero", set("/problem/orbital_direction", {0, 0, 0}), {"/problem/orbital_direction"}),
      spec_case("spacing 0", set("/problem/resolution/spacing_at_impact_m", 0), {"/problem/resolution/spacing_at_impact_m"}),
      spec_case("shell ratio 5", set("/problem/resolution/shell_ratio", 5), {"/problem/resolution/shell_ratio", "[1, 3]"}),
      spec_case("frame axes parallel", set("/problem/frame/y_axis", {1, 0, 0}), {"/problem/frame/y_axis", "perpendicular"}),
      spec_case("crater time negative", set("/problem/crater", {{"times_s", {-1}}}), {"/problem/crater/times_s"}),
      spec_case("damage threshold 2", set("/problem/damage_threshold", 2), {"/problem/damage_threshold", "[0, 1]"}),
      // Materials.
      spec_case("porosity 1.5", set("/target/material/porosity/porosity", 1.5),
                {"/target/material/porosity/porosity", "[0, 1)"}),
      spec_case("porosity negative", set("/target/material/porosity/porosity", -0.1), {"/target/material/porosity/porosity"}),
      spec_case("Y_s0_Pa typo", set("/target/material/strength/Y_s0_Pa_typo", 1e7),
                {"/target/material/strength/Y_s0_Pa_typo", "unknown key"}),
      spec_case("unknown EOS", set("/target/material/eos/type", "ideal_gas_typo"), {"/target/material/eos/type"}),
      spec_case("unknown strength model", set("/target/material/strength/model", "granite"),
                {"/target/material/strength/model"}),
      // Text that JSON values cannot express.
      spec_text_case("t_end_s 1e400", "\"t_end_s\": 0.005", "\"t_end_s\": 1e400",
                     {"line ", "column ", "1e400", "outside the range of a double"}),
      spec_text_case("duplicate key in controls", "\"t_end_s\": 0.005", "\"t_end_s\": 0.005, \"t_end_s\": 1.0",
                     {"/controls/t_end_s", "appears twice"}),
      spec_text_case("duplicate key in a nested object", "\"shell_ratio\": 1.15", "\"shell_ratio\": 1.15, \"shell_ratio\": 1.2",
                     {"/problem/resolution/shell_ratio", "appears twice"}),
      spec_text_case("duplicate top-level section", "\"controls\": {", "\"controls\": {}, \"controls\": {",
                     {"/controls", "appears twice"}),
      spec_text_case("trailing comma", "\"t_end_s\": 0.005\n", "\"t_end_s\": 0.005,\n", {"line ", "column ", "not valid JSON"}),
      spec_text_case("a comment", "\"controls\": {", "// the controls\n\"controls\": {", {"line ", "not valid JSON"}),
      raw_spec_case("empty file", "", {"empty"}),
      raw_spec_case("only whitespace", " \n\t\n", {"empty"}),
      raw_spec_case("truncated object", "{\"problem\": {\"type\": \"impact\"", {"line 1", "not valid JSON"}),
      raw_spec_case("an array, not an object", "[1, 2, 3]", {"/", "expected a JSON object"}),
      raw_spec_case("text after the object", "{\"controls\": {}} trailing", {"line 1", "not valid JSON"}),
      raw_spec_case("binary junk", std::string("\x89PNG\r\n\x1a\n\0\0", 10), {"line 1", "not valid JSON"}),
      raw_spec_case("a number", "42", {"expected a JSON object"}),
      raw_spec_case("objects nested 200,000 deep", nested_objects(200000), {"/a/a/a/a", "nested deeper than 256 levels"}),
      raw_spec_case("arrays nested 1,000,000 deep", std::string(1000000, '[') + std::string(1000000, ']'),
                    {"/0/0/0/0", "nested deeper than 256 levels"}),
  };
}

// --- run folders and the command line -----------------------------------------------------------------

std::vector<Case> folder_and_cli_cases() {
  std::vector<Case> cases{
      run_folder_case("a picture in snapshots/", "snapshots/IMG_0001.jpg", "x"),
      run_folder_case("notes in checkpoint/", "checkpoint/notes.md", "y"),
      run_folder_case("a checkpoint-named text file", "checkpoint/ckpt_0000000010.h5", "not hdf5"),
      run_folder_case("a snapshot-named text file", "snapshots/snap_0003.h5", "not hdf5"),
      run_folder_case("a snapshot XDMF that is not XDMF", "snapshots/snap_0003.xdmf", "hello"),
      {"a folder in snapshots/",
       [](const fs::path& dir) {
         write_json(dir / "spec.json", hostile::demo_tiny_spec());
         write_text(dir / "out" / "snapshots" / "mine" / "keep.txt", "z");
         return std::vector<std::string>{"solve", str(dir / "spec.json"), "--out", str(dir / "out")};
       },
       2, {"{dir}/out/snapshots/mine", "not a file deflect wrote"}},
      {"demo --fresh into a folder holding other files",
       [](const fs::path& dir) {
         write_text(dir / "home" / "thesis.tex", "years of work");
         write_text(dir / "home" / "runs" / "old.txt", "");
         return std::vector<std::string>{"demo", "--out", str(dir / "home"), "--fresh"};
       },
       2, {"{dir}/home/thesis.tex", "not written by deflect demo"}},
      run_folder_case("a text history.h5", "history.h5", "my history"),
      run_folder_case("a history.h5.csv of another program", "history.h5.csv", "a,b\n1,2\n"),
      run_folder_case("a result.json of another program", "result.json", "{\"score\": 3}"),
      run_folder_case("a run.json that is not a run spec", "run.json", "{\"notes\": \"mine\"}"),
      {"a shape file that is empty",
       [](const fs::path& dir) {
         auto spec = hostile::demo_tiny_spec();
         write_text(dir / "empty.obj", "");
         spec["problem"]["shape"]["file"] = str(dir / "empty.obj");
         write_json(dir / "spec.json", spec);
         return std::vector<std::string>{"solve", str(dir / "spec.json"), "--out", str(dir / "out")};
       },
       2, {"{dir}/spec.json", "/problem/shape/file"}},
      {"a shape file of text",
       [](const fs::path& dir) {
         auto spec = hostile::demo_tiny_spec();
         write_text(dir / "shape.obj", "this is not a mesh\nv 1 2\nf 1 2 3\n");
         spec["problem"]["shape"]["file"] = str(dir / "shape.obj");
         write_json(dir / "spec.json", spec);
         return std::vector<std::string>{"solve", str(dir / "spec.json"), "--out", str(dir / "out")};
       },
       2, {"{dir}/spec.json", "/problem/shape/file"}},
      {"a shape file that is a folder",
       [](const fs::path& dir) {
         auto spec = hostile::demo_tiny_spec();
         fs::create_directories(dir / "shape.obj");
         spec["problem"]["shape"]["file"] = str(dir / "shape.obj");
         write_json(dir / "spec.json", spec);
         return std::vector<std::string>{"solve", str(dir / "spec.json"), "--out", str(dir / "out")};
       },
       2, {"{dir}/spec.json", "/problem/shape/file"}},
      {"--out names a file",
       [](const fs::path& dir) {
         write_json(dir / "spec.json", hostile::demo_tiny_spec());
         write_text(dir / "out", "a file");
         return std::vector<std::string>{"solve", str(dir / "spec.json"), "--out", str(dir / "out")};
       },
       2, {"{dir}/out", "names a file"}},
      {"solve without --out",
       [](const fs::path& dir) {
         write_json(dir / "spec.json", hostile::demo_tiny_spec());
         return std::vector<std::string>{"solve", str(dir / "spec.json")};
       },
       2, {"--out", "required"}},
      {"solve of a spec that does not exist",
       [](const fs::path& dir) { return std::vector<std::string>{"solve", str(dir / "nope.json"), "--out", str(dir / "o")}; },
       2, {"{dir}/nope.json"}},
      {"solve of a folder",
       [](const fs::path& dir) {
         fs::create_directories(dir / "folder.json");
         return std::vector<std::string>{"solve", str(dir / "folder.json"), "--out", str(dir / "o")};
       },
       2, {"{dir}/folder.json"}},
      {"solve with an unknown option",
       [](const fs::path& dir) {
         write_json(dir / "spec.json", hostile::demo_tiny_spec());
         return std::vector<std::string>{"solve", str(dir / "spec.json"), "--out", str(dir / "o"), "--bogus"};
       },
       2, {"--bogus"}},
      {"solve --threads 0",
       [](const fs::path& dir) {
         write_json(dir / "spec.json", hostile::demo_tiny_spec());
         return std::vector<std::string>{"solve", str(dir / "spec.json"), "--out", str(dir / "o"), "--threads", "0"};
       },
       2, {"--threads"}},
  };
  const std::vector<std::pair<std::vector<std::string>, std::vector<std::string>>> usage{
      {{"sovle"}, {"unknown command 'sovle'", "solve"}},
      {{"campaign", "frobnicate"}, {"unknown command 'frobnicate'", "deflect campaign", "new"}},
      {{"campaign"}, {"subcommand"}},
      {{"analyze"}, {"subcommand"}},
      {{}, {"subcommand"}},
      {{"verify", "nonsense"}, {"nonsense"}},
      {{"query"}, {"--db", "required"}},
      {{"extrapolate", "/nonexistent/run"}, {"/nonexistent/run"}},
      {{"--no-such-flag"}, {"unknown option '--no-such-flag'"}},
      {{"campaign", "--db", "x.sqlite"}, {"unknown option '--db' for `deflect campaign`"}},
  };
  for (const auto& [args, expected] : usage) {
    std::string name = "usage:";
    for (const auto& a : args) name += " " + a;
    cases.push_back({name, [args](const fs::path&) { return args; }, 2, expected});
  }
  return cases;
}

// --- campaigns, databases and histories ----------------------------------------------------------------

/// A campaign config (demo_tiny template) with `spoil` applied; `deflect campaign new c.json --db c.sqlite`.
Case campaign_case(std::string name, std::function<void(json&)> spoil, std::vector<std::string> expected) {
  expected.insert(expected.begin(), "{dir}/c.json");
  return {std::move(name),
          [spoil](const fs::path& dir) {
            auto doc = hostile::demo_tiny_campaign();
            spoil(doc);
            write_json(dir / "c.json", doc);
            return std::vector<std::string>{"campaign", "new", str(dir / "c.json"), "--db", str(dir / "c.sqlite")};
          },
          2, std::move(expected)};
}

/// A database made by `campaign new` from the valid demo_tiny campaign, then `damage` applied to it.
fs::path make_database(const fs::path& dir, const std::function<void(const fs::path&)>& damage = {}) {
  write_json(dir / "c.json", hostile::demo_tiny_campaign());
  campaign::create_campaign(str(dir / "c.json"), str(dir / "c.sqlite"));
  if (damage) damage(dir / "c.sqlite");
  return dir / "c.sqlite";
}

void sql(const fs::path& db, const std::string& statement) {
  sqlite3* handle = nullptr;
  REQUIRE(sqlite3_open(db.c_str(), &handle) == SQLITE_OK);
  REQUIRE(sqlite3_exec(handle, statement.c_str(), nullptr, nullptr, nullptr) == SQLITE_OK);
  sqlite3_close(handle);
}

std::vector<Case> campaign_and_data_cases() {
  auto axis = [](std::string name, std::string key, json value) {
    return [=](json& doc) { doc["campaign"]["phases"][0]["axes"][name][key] = value; };
  };
  std::vector<Case> cases{
      campaign_case("binding to a key the solver does not read",
                    [](json& doc) { doc["campaign"]["bindings"][1]["pointer"] = "/target/material/strength/Y_s0_Pa_typo"; },
                    {"/campaign/phases/0/axes/Y_s0_Pa/min", "/target/material/strength/Y_s0_Pa_typo", "unknown key"}),
      campaign_case("axis range the solver refuses", axis("porosity", "max", 1.5),
                    {"/campaign/phases/0/axes/porosity/max", "porosity = 1.5", "/target/material/porosity/porosity"}),
      campaign_case("axis end below a parameter the solver requires smaller", axis("Y_s0_Pa", "min", 1e-5),
                    {"/campaign/phases/0/axes/Y_s0_Pa/min", "Y_s0_Pa = 1e-05"}),
      campaign_case("log axis min above max (%g, not %f)",
                    [](json& doc) {
                      doc["campaign"]["phases"][0]["axes"]["Y_s0_Pa"] = {{"min", 2e-6}, {"max", 1e-6}, {"scale", "log"}};
                    },
                    {"/campaign/phases/0", "min (2e-06) must be less than max (1e-06)"}),
      campaign_case("log axis with min 0", axis("Y_s0_Pa", "min", 0), {"/campaign/phases/0", "positive bounds, min is 0"}),
      campaign_case("tolerance 0", [](json& doc) { doc["campaign"]["target"]["tolerance_m_s"] = 0; },
                    {"/campaign/target/tolerance_m_s"}),
      campaign_case("binding to an unknown axis", [](json& doc) { doc["campaign"]["bindings"][0]["axis"] = "porosty"; },
                    {"/campaign/bindings/0/axis"}),
      campaign_case("first scan of 1 run", [](json& doc) { doc["campaign"]["phases"][0]["first_scan_runs"] = 1; },
                    {"/campaign/phases/0/first_scan_runs"}),
      campaign_case("unknown campaign key", [](json& doc) { doc["campaign"]["max_run"] = 3; },
                    {"/campaign/max_run", "unknown key"}),
      {"duplicate key in a campaign config",
       [](const fs::path& dir) {
         write_text(dir / "c.json", replaced(hostile::demo_tiny_campaign().dump(2), "\"scans\": 1", "\"scans\": 1, \"scans\": 5"));
         return std::vector<std::string>{"campaign", "new", str(dir / "c.json"), "--db", str(dir / "c.sqlite")};
       },
       2, {"{dir}/c.json", "/campaign/phases/0/scans", "appears twice"}},
      {"a second campaign in one database",
       [](const fs::path& dir) {
         make_database(dir);
         write_json(dir / "c2.json", hostile::demo_tiny_campaign("second"));
         return std::vector<std::string>{"campaign", "new", str(dir / "c2.json"), "--db", str(dir / "c.sqlite")};
       },
       2, {"{dir}/c.sqlite", "already holds campaign 'hostile'", "its own --db"}},
      {"the same campaign twice",
       [](const fs::path& dir) {
         make_database(dir);
         return std::vector<std::string>{"campaign", "new", str(dir / "c.json"), "--db", str(dir / "c.sqlite")};
       },
       2, {"{dir}/c.sqlite", "already holds campaign 'hostile'", "resume it with `deflect campaign run"}},
      {"campaign run on a 0-byte file",
       [](const fs::path& dir) {
         write_text(dir / "empty.sqlite", "");
         return std::vector<std::string>{"campaign", "run", "--db", str(dir / "empty.sqlite")};
       },
       1, {"{dir}/empty.sqlite", "empty file", "campaign new"}},
      {"query on a 0-byte file",
       [](const fs::path& dir) {
         write_text(dir / "empty.sqlite", "");
         return std::vector<std::string>{"query", "--db", str(dir / "empty.sqlite")};
       },
       1, {"{dir}/empty.sqlite", "empty file"}},
      {"query --db naming a folder",
       [](const fs::path& dir) {
         fs::create_directories(dir / "dbdir");
         return std::vector<std::string>{"query", "--db", str(dir / "dbdir")};
       },
       1, {"{dir}/dbdir", "is a folder"}},
      {"status --db naming a folder",
       [](const fs::path& dir) {
         fs::create_directories(dir / "dbdir");
         return std::vector<std::string>{"campaign", "status", "--db", str(dir / "dbdir")};
       },
       1, {"{dir}/dbdir", "is a folder"}},
      {"query on a text file",
       [](const fs::path& dir) {
         write_text(dir / "notes.sqlite", "these are my notes\n");
         return std::vector<std::string>{"query", "--db", str(dir / "notes.sqlite")};
       },
       1, {"{dir}/notes.sqlite", "not a deflect database"}},
      {"query on a database that does not exist",
       [](const fs::path& dir) { return std::vector<std::string>{"query", "--db", str(dir / "none.sqlite")}; },
       1, {"{dir}/none.sqlite", "no such database"}},
      {"query on a truncated database",
       [](const fs::path& dir) {
         make_database(dir, [](const fs::path& db) { fs::resize_file(db, fs::file_size(db) / 2); });
         return std::vector<std::string>{"query", "--db", str(dir / "c.sqlite")};
       },
       1, {"{dir}/c.sqlite", "damaged", ".recover"}},
      {"status on a database with a dropped table",
       [](const fs::path& dir) {
         make_database(dir, [](const fs::path& db) { sql(db, "DROP TABLE fits"); });
         return std::vector<std::string>{"campaign", "status", "--db", str(dir / "c.sqlite")};
       },
       1, {"{dir}/c.sqlite", "damaged", "'fits' is missing"}},
      {"query --range on a text column",
       [](const fs::path& dir) {
         make_database(dir);
         return std::vector<std::string>{"query", "--db", str(dir / "c.sqlite"), "--range", "state=0:1"};
       },
       2, {"'state' does not hold numbers", "porosity"}},
      {"query --range on an unknown column",
       [](const fs::path& dir) {
         make_database(dir);
         return std::vector<std::string>{"query", "--db", str(dir / "c.sqlite"), "--range", "porosty=0:1"};
       },
       2, {"no column 'porosty'"}},
      {"query --range that is not a range",
       [](const fs::path& dir) {
         make_database(dir);
         return std::vector<std::string>{"query", "--db", str(dir / "c.sqlite"), "--range", "porosity=high"};
       },
       2, {"--range", "high"}},
      {"extrapolate a folder without a history",
       [](const fs::path& dir) {
         fs::create_directories(dir / "run");
         return std::vector<std::string>{"extrapolate", str(dir / "run")};
       },
       2, {"{dir}/run", "no history.h5"}},
      {"rerun --set with a number beyond a double",
       [](const fs::path& dir) {
         make_database(dir);
         return std::vector<std::string>{"campaign", "rerun", "--db", str(dir / "c.sqlite"), "--runs", "1",
                                         "--set", "/target/material/strength/Y_s0_Pa=1e400"};
       },
       2, {"--set /target/material/strength/Y_s0_Pa", "1e400"}},
      {"rerun --set with a bare word",
       [](const fs::path& dir) {
         make_database(dir);
         return std::vector<std::string>{"campaign", "rerun", "--db", str(dir / "c.sqlite"), "--runs", "1",
                                         "--set", "/target/material/eos/material=granite"};
       },
       2, {"--set /target/material/eos/material", "strings need their quotes"}},
      {"extrapolate a history.h5 that is not HDF5",
       [](const fs::path& dir) {
         write_text(dir / "run" / "history.h5", "not an HDF5 file\n");
         return std::vector<std::string>{"extrapolate", str(dir / "run")};
       },
       1, {"{dir}/run/history.h5"}},
      {"campaign new --db naming a folder",
       [](const fs::path& dir) {
         write_json(dir / "c.json", hostile::demo_tiny_campaign());
         fs::create_directories(dir / "dbdir");
         return std::vector<std::string>{"campaign", "new", str(dir / "c.json"), "--db", str(dir / "dbdir")};
       },
       1, {"{dir}/dbdir", "is a folder"}},
      {"campaign new of a config that is a folder",
       [](const fs::path& dir) {
         fs::create_directories(dir / "c.json");
         return std::vector<std::string>{"campaign", "new", str(dir / "c.json"), "--db", str(dir / "c.sqlite")};
       },
       2, {"{dir}/c.json"}},
      {"campaign new of a run spec without a campaign section",
       [](const fs::path& dir) {
         write_json(dir / "c.json", hostile::demo_tiny_spec());
         return std::vector<std::string>{"campaign", "new", str(dir / "c.json"), "--db", str(dir / "c.sqlite")};
       },
       2, {"{dir}/c.json", "/campaign"}},
      {"campaign status on a 0-byte file",
       [](const fs::path& dir) {
         write_text(dir / "empty.sqlite", "");
         return std::vector<std::string>{"campaign", "status", "--db", str(dir / "empty.sqlite")};
       },
       1, {"{dir}/empty.sqlite", "empty file"}},
      {"report on a text file",
       [](const fs::path& dir) {
         write_text(dir / "notes.sqlite", "these are my notes\n");
         return std::vector<std::string>{"report", "--db", str(dir / "notes.sqlite"), "-o", str(dir / "r.html")};
       },
       1, {"{dir}/notes.sqlite", "not a deflect database"}},
      {"extrapolate a history with a NaN row",
       [](const fs::path& dir) {
         write_text(dir / "run" / "history.h5.csv",
                    "time [s],delta_v [m/s]\n0,-1\n0.1,-1.5\n0.2,nan\n0.3,-1.7\n0.4,-1.75\n0.5,-1.77\n");
         return std::vector<std::string>{"extrapolate", str(dir / "run" / "history.h5.csv")};
       },
       2, {"{dir}/run/history.h5.csv", "line 4", "delta_v is not finite"}},
  };
  return cases;
}

std::string expand(std::string text, const fs::path& dir) {
  for (auto at = text.find("{dir}"); at != std::string::npos; at = text.find("{dir}"))
    text.replace(at, 5, dir.string());
  return text;
}

}  // namespace

TEST_CASE("hostile input: every case is refused with its exit code, file and place, and changes nothing",
          "[hostile]") {
  std::vector<Case> cases = spec_cases();
  for (auto part : {folder_and_cli_cases(), campaign_and_data_cases()})
    cases.insert(cases.end(), part.begin(), part.end());
  CHECK(cases.size() >= 60);
  std::cout << "hostile input catalogue: " << cases.size() << " cases\n";
  TempDir root("hostile");
  std::set<std::string> names;
  for (std::size_t k = 0; k < cases.size(); ++k) {
    const Case& c = cases[k];
    INFO("case " << k << ": " << c.name);
    CHECK(names.insert(c.name).second);
    const fs::path dir = root / ("case-" + std::to_string(k));
    fs::create_directories(dir);
    const auto args = c.prepare(dir);
    const auto before = hostile::fingerprint(dir);
    const auto outcome = hostile::run_deflect(args);
    INFO("output: " << outcome.all());
    CHECK(outcome.exit_code == c.exit_code);
    for (const auto& expected : c.expected) CHECK_THAT(outcome.all(), Catch::Contains(expand(expected, dir)));
    CHECK_THAT(outcome.all(), !Catch::Contains("HDF5-DIAG") && !Catch::Contains("[json.exception"));
    CHECK(hostile::fingerprint(dir) == before);
  }
}

}  // namespace deflect::test
