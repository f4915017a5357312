// Fault injection for the resume tests (campaign_faults.hpp).
#include "deflect/campaign/campaign_faults.hpp"

#include <signal.h>
#include <unistd.h>

#include <cstdlib>
#include <string>

namespace deflect::campaign {

void fault_point(const char* point) {
  static const std::string spec = [] {
    const char* value = std::getenv("DEFLECT_CAMPAIGN_FAULT");
    return std::string(value ? value : "");
  }();
  if (spec.empty()) return;
  static long passes = 0;
  const auto colon = spec.rfind(':');
  if (spec.compare(0, colon, point) != 0) return;
  const long wanted = colon == std::string::npos ? 1 : std::strtol(spec.c_str() + colon + 1, nullptr, 10);
  if (++passes >= wanted) ::kill(::getpid(), SIGKILL);
}

}  // namespace deflect::campaign
