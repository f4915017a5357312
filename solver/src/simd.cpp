// Which vector instruction set the batch kernels run with (deflect/solver/simd.hpp).
#include "deflect/solver/simd.hpp"

#include <algorithm>
#include <cstdlib>
#include <cstring>
#include <iterator>
#include <stdexcept>
#include <string>

namespace deflect::solver::pair {

namespace {

constexpr SimdLevel kLevels[] = {SimdLevel::sse2, SimdLevel::avx2, SimdLevel::avx512};

SimdLevel host_simd_level() {
  SimdLevel level = SimdLevel::sse2;
  for (SimdLevel candidate : kLevels) {
    if (simd_level_supported(candidate)) level = candidate;
  }
  if (const char* cap = std::getenv("DEFLECT_SIMD"); cap != nullptr && *cap != '\0') {
    const SimdLevel* asked = std::find_if(std::begin(kLevels), std::end(kLevels),
                                          [&](SimdLevel l) { return std::strcmp(cap, simd_level_name(l)) == 0; });
    if (asked == std::end(kLevels)) {
      throw std::invalid_argument("DEFLECT_SIMD=" + std::string(cap) + ": expected sse2, avx2 or avx512");
    }
    if (static_cast<int>(*asked) < static_cast<int>(level)) level = *asked;
  }
  return level;
}

}  // namespace

const char* simd_level_name(SimdLevel level) {
  switch (level) {
    case SimdLevel::avx2: return "avx2";
    case SimdLevel::avx512: return "avx512";
    case SimdLevel::sse2: break;
  }
  return "sse2";
}

bool simd_level_supported(SimdLevel level) {
  __builtin_cpu_init();
  switch (level) {
    case SimdLevel::avx2: return __builtin_cpu_supports("avx2");
    case SimdLevel::avx512: return __builtin_cpu_supports("avx512f");
    case SimdLevel::sse2: break;
  }
  return true;
}

SimdLevel best_simd_level() {
  static const SimdLevel level = host_simd_level();
  return level;
}

}  // namespace deflect::solver::pair
