// libFuzzer target (scripts/fuzz.sh) and corpus replay (CTest "fuzz: ..."): what `campaign new` reads
// before it writes anything, on arbitrary bytes written to a file: load_campaign_config, then the
// solver's check of the run template with each axis at both ends (check_template_at_axis_ends).
// Either the config is accepted or a ConfigError names the file; any other exception, or a crash, is
// a bug. For an accepted config, the run spec of each phase's midpoint must be made without error
// and hold a number at every binding's pointer (what each run's run.json gets).
#include "deflect/campaign/config.hpp"
#include "deflect/solver/config.hpp"

#include <unistd.h>

#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <exception>
#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using namespace deflect;
  static const std::string path = (std::filesystem::temp_directory_path() /
                                   ("deflect-fuzz-" + std::to_string(::getpid()) + "-campaign.json")).string();
  {
    std::ofstream out(path, std::ios::binary | std::ios::trunc);
    out.write(reinterpret_cast<const char*>(data), static_cast<std::streamsize>(size));
  }
  campaign::CampaignConfig config;
  try {
    config = campaign::load_campaign_config(path);
    campaign::check_template_at_axis_ends(config);
  } catch (const solver::ConfigError& e) {
    if (std::string(e.what()).rfind(path + ": ", 0) != 0) {
      std::fprintf(stderr, "refusal does not name the file: %s\n", e.what());
      std::abort();
    }
    return 0;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "not a ConfigError: %s\n", e.what());
    std::abort();
  }
  try {
    for (const auto& phase : config.phases) {
      std::vector<double> middle;
      for (const auto& axis : phase.space.axes()) middle.push_back(0.5 * (axis.min + axis.max));
      const auto spec = campaign::make_run_spec(config, middle);
      for (const auto& binding : config.bindings)
        if (!spec.at(nlohmann::json::json_pointer(binding.pointer)).is_number()) std::abort();
    }
  } catch (const std::exception& e) {
    std::fprintf(stderr, "an accepted config gives no run spec: %s\n", e.what());
    std::abort();
  }
  return 0;
}
