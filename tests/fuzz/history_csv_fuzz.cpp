// libFuzzer target (scripts/fuzz.sh) and corpus replay (CTest "fuzz: ..."): the history's CSV reader
// (what `deflect extrapolate` and the campaign read while a run is going) on arbitrary bytes. It either
// returns a table whose every row has one value per named column, or throws std::runtime_error
// naming the file.
#include "deflect/solver/output.hpp"

#include <unistd.h>

#include <cstdint>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <stdexcept>
#include <string>

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  static const std::string path =
      (std::filesystem::temp_directory_path() / ("deflect-fuzz-" + std::to_string(::getpid()) + ".csv")).string();
  {
    std::ofstream out(path, std::ios::binary | std::ios::trunc);
    out.write(reinterpret_cast<const char*>(data), static_cast<std::streamsize>(size));
  }
  try {
    const auto history = deflect::solver::output::read_history_csv(path);
    if (history.names.size() != history.units.size() || history.names.empty()) std::abort();
    for (const auto& row : history.rows)
      if (row.size() != history.names.size()) std::abort();
  } catch (const std::runtime_error& e) {
    if (std::string(e.what()).rfind(path, 0) != 0) std::abort();
  }
  return 0;
}
