#include "deflect/solver/parallel.hpp"

#include <cstdlib>
#include <string>

namespace deflect::solver {

namespace {
int initial_threads() {
  // OMP_NUM_THREADS sets the default; without it one thread, not all cores: a campaign runs
  // several solver processes side by side and budgets cores itself.
  if (const char* env = std::getenv("OMP_NUM_THREADS")) {
    try {
      const int n = std::stoi(env);
      if (n >= 1) return n;
    } catch (...) {
    }
  }
  return 1;
}
int& thread_setting() {
  static int threads = initial_threads();
  return threads;
}
}  // namespace

int max_threads() { return thread_setting(); }
void set_threads(int threads) { thread_setting() = std::max(1, threads); }

}  // namespace deflect::solver
