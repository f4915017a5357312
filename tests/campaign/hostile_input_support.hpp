#pragma once
// Shared pieces of the hostile-input catalogue (hostile_input_test.cpp): the `deflect` command line
// run in this process with its output captured, a fingerprint of every file under a folder, and the
// valid inputs each case spoils.
#include "campaign_test_support.hpp"

#include "deflect/campaign/cli.hpp"

#include <nlohmann/json.hpp>

#include <functional>
#include <map>
#include <sstream>
#include <string>
#include <vector>

namespace deflect::test::hostile {

struct CliOutcome {
  int exit_code = -1;
  std::string out, err;
  [[nodiscard]] std::string all() const { return err + out; }
};

/// `deflect ARGS...` through deflect::campaign::run_cli (what main() calls), std::cout and std::cerr
/// captured. In-process: the catalogue's ~90 cases take about a second instead of ~90 MPI starts.
inline CliOutcome run_deflect(const std::vector<std::string>& args) {
  std::vector<std::string> words{"deflect"};
  words.insert(words.end(), args.begin(), args.end());
  std::vector<char*> argv;
  for (auto& word : words) argv.push_back(word.data());
  argv.push_back(nullptr);
  std::ostringstream out, err;
  auto* old_out = std::cout.rdbuf(out.rdbuf());
  auto* old_err = std::cerr.rdbuf(err.rdbuf());
  CliOutcome outcome;
  try {
    outcome.exit_code = campaign::run_cli(static_cast<int>(words.size()), argv.data());
  } catch (...) {
    std::cout.rdbuf(old_out);
    std::cerr.rdbuf(old_err);
    throw;
  }
  std::cout.rdbuf(old_out);
  std::cerr.rdbuf(old_err);
  outcome.out = out.str();
  outcome.err = err.str();
  return outcome;
}

/// Every path under `root` (folders too) with its kind, size and content: two fingerprints are equal
/// only if nothing was created, deleted or changed.
inline std::map<std::string, std::string> fingerprint(const fs::path& root) {
  std::map<std::string, std::string> files;
  for (const auto& entry : fs::recursive_directory_iterator(root)) {
    const std::string name = fs::relative(entry.path(), root).string();
    if (entry.is_directory()) {
      files[name] = "<folder>";
      continue;
    }
    std::ifstream in(entry.path(), std::ios::binary);
    std::ostringstream content;
    content << in.rdbuf();
    files[name] = std::to_string(content.str().size()) + ":" + std::to_string(std::hash<std::string>{}(content.str()));
  }
  return files;
}

inline void write_text(const fs::path& path, const std::string& text) {
  fs::create_directories(path.parent_path());
  std::ofstream out(path, std::ios::binary);
  out << text;
}

/// configs/demo_tiny.json with its shape file made absolute (the spec is copied to a temp folder).
inline nlohmann::json demo_tiny_spec() {
  auto spec = read_json(fs::path(DEFLECT_SOURCE_DIR) / "configs" / "demo_tiny.json");
  auto& file = spec["problem"]["shape"]["file"];
  file = (fs::path(DEFLECT_SOURCE_DIR) / file.get<std::string>()).string();
  return spec;
}

/// demo_tiny as a campaign config over porosity and Y_s0_Pa, run by deflect itself (so `campaign
/// new` checks the template with the solver's reader).
inline nlohmann::json demo_tiny_campaign(const std::string& name = "hostile") {
  auto doc = demo_tiny_spec();
  doc["campaign"] = {
      {"name", name},
      {"target", {{"delta_v_m_s", -6.9}, {"tolerance_m_s", 0.5}}},
      {"bindings",
       {{{"axis", "porosity"}, {"pointer", "/target/material/porosity/porosity"}},
        {{"axis", "Y_s0_Pa"}, {"pointer", "/target/material/strength/Y_s0_Pa"}}}},
      {"phases",
       {{{"name", "wide"},
         {"axes",
          {{"porosity", {{"min", 0.1}, {"max", 0.5}, {"scale", "linear"}}},
           {"Y_s0_Pa", {{"min", 1e6}, {"max", 1e8}, {"scale", "log"}}}}},
         {"scans", 1},
         {"first_scan_runs", 4}}}},
      {"launcher", {{"kind", "local"}, {"cores", 1}}}};
  return doc;
}

/// Replaces the first `from` in `text` (REQUIREd to be there: a fixture that no longer matches fails).
inline std::string replaced(std::string text, const std::string& from, const std::string& to) {
  const auto at = text.find(from);
  if (at == std::string::npos) throw std::logic_error("fixture text has no '" + from + "'");
  return text.replace(at, from.size(), to);
}

}  // namespace deflect::test::hostile
