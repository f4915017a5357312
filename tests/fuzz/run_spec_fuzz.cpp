// libFuzzer target (scripts/fuzz.sh) and corpus replay (CTest "fuzz: ..."): the run-spec reader of
// `deflect solve` and `campaign new` on arbitrary bytes written to a file. load_run_spec, then the
// checks that build nothing (check_run_spec_without_setup: controls, numerics, both materials), either
// accept the spec or throw ConfigError naming the file; any other exception, or a crash, is a bug.
// An accepted spec's resolved form (what run.json holds) must be read back to the same controls.
#include "deflect/solver/run_spec.hpp"

#include <unistd.h>

#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <exception>
#include <filesystem>
#include <fstream>
#include <string>

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using namespace deflect::solver;
  static const std::string path =
      (std::filesystem::temp_directory_path() / ("deflect-fuzz-" + std::to_string(::getpid()) + "-run.json")).string();
  {
    std::ofstream out(path, std::ios::binary | std::ios::trunc);
    out.write(reinterpret_cast<const char*>(data), static_cast<std::streamsize>(size));
  }
  try {
    const RunSpec spec = load_run_spec(path);
    check_run_spec_without_setup(spec.document, path, spec.base_dir);
    // run.json is read again by restarts and by `campaign run`: the resolved spec must be a spec.
    const RunSpec again = run_spec_from_json(spec.resolved(), path, spec.base_dir);
    if (to_json(again.controls) != to_json(spec.controls)) std::abort();
  } catch (const ConfigError& e) {
    if (std::string(e.what()).rfind(path + ": ", 0) != 0) {
      std::fprintf(stderr, "refusal does not name the file: %s\n", e.what());
      std::abort();
    }
  } catch (const std::exception& e) {
    std::fprintf(stderr, "not a ConfigError: %s\n", e.what());
    std::abort();
  }
  return 0;
}
