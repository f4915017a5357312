// Link-time stand-ins for functions that the fuzz targets' sources name but never call, so a target
// links from a short list of sources instead of the whole solver: launcher.cpp's factory names the
// in-process launcher (which runs deflect::solver::solve), and query_cli.cpp registers the analyze
// and status commands next to `query`. Each aborts, so a call would show up as a crash at once.
#include "deflect/campaign/analyze.hpp"
#include "deflect/campaign/launcher.hpp"
#include "deflect/campaign/status.hpp"

#include <CLI/CLI.hpp>

#include <cstdio>
#include <cstdlib>

namespace deflect::campaign {

namespace {
[[noreturn]] void unreached(const char* what) {
  std::fprintf(stderr, "fuzz target called %s, which it was linked without\n", what);
  std::abort();
}
}  // namespace

std::unique_ptr<Launcher> make_inprocess_launcher(int, InProcessSolve) { unreached("make_inprocess_launcher"); }
void add_analyze_commands(CLI::App&) { unreached("add_analyze_commands"); }
void add_status_commands(CLI::App&) { unreached("add_status_commands"); }

}  // namespace deflect::campaign
