// TEST DOUBLE executable: `deflect-model-solver RUN.json [--out DIR] [--restart]` (model_solver.hpp).
#include "model_solver.hpp"

#include <csignal>
#include <cstring>
#include <iostream>

namespace {
volatile std::sig_atomic_t stop_requested = 0;
void on_stop(int) { stop_requested = 1; }
}  // namespace

int main(int argc, char** argv) {
  deflect::test::ModelSolveRequest request;
  for (int i = 1; i < argc; ++i) {
    if (std::strcmp(argv[i], "--out") == 0 && i + 1 < argc) {
      request.out_dir = argv[++i];
    } else if (std::strcmp(argv[i], "--restart") == 0) {
      request.restart = true;
    } else if (std::strcmp(argv[i], "solve") == 0 && request.spec_path.empty()) {
      continue;  // accept `... solve RUN.json` like the real binary
    } else {
      request.spec_path = argv[i];
    }
  }
  if (request.spec_path.empty()) {
    std::cerr << "usage: deflect-model-solver RUN.json [--out DIR] [--restart]\n";
    return 2;
  }
  std::signal(SIGTERM, on_stop);
  std::signal(SIGINT, on_stop);
  return deflect::test::run_model_solver(request, [] { return stop_requested != 0; });
}
