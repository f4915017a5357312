// libFuzzer target (scripts/fuzz.sh) and corpus replay (CTest "fuzz: ..."): deflect's strict JSON
// reader against nlohmann's own parser. Whatever the input, the strict reader either returns exactly
// the document nlohmann builds, or refuses with a ConfigError naming the file; it refuses input that
// nlohmann accepts only for a key given twice in one object or nesting deeper than it allows.
#include "deflect/solver/config.hpp"

#include <cstdint>
#include <cstdlib>
#include <string>

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string text(reinterpret_cast<const char*>(data), size);
  nlohmann::json strict;
  std::string refusal;
  try {
    strict = deflect::solver::parse_json_text(text, "fuzz.json");
  } catch (const deflect::solver::ConfigError& e) {
    refusal = e.what();
  }
  nlohmann::json plain;
  bool plain_accepts = true;
  try {
    plain = nlohmann::json::parse(text);
  } catch (const nlohmann::json::exception&) {
    plain_accepts = false;
  }
  if (refusal.empty()) {
    if (!plain_accepts || strict != plain) std::abort();
  } else {
    if (refusal.rfind("fuzz.json: ", 0) != 0) std::abort();
    if (plain_accepts && refusal.find("appears twice") == std::string::npos &&
        refusal.find("nested deeper than") == std::string::npos)
      std::abort();
  }
  return 0;
}
