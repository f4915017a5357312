// Run states, their transitions, and the readers of the run contract's JSON.
#include "deflect/db/errors.hpp"
#include "deflect/db/records.hpp"
#include "deflect/db/store.hpp"

#include <array>
#include <cmath>
#include <utility>

namespace deflect::db {

namespace {
constexpr std::array<std::pair<RunState, const char*>, 6> state_names{{
    {RunState::planned, "planned"},
    {RunState::submitted, "submitted"},
    {RunState::running, "running"},
    {RunState::finished, "finished"},
    {RunState::stopped_early, "stopped_early"},
    {RunState::failed, "failed"},
}};
}  // namespace

const char* to_string(RunState state) {
  for (const auto& [s, name] : state_names)
    if (s == state) return name;
  return "unknown";
}

RunState run_state_from_string(std::string_view name) {
  for (const auto& [s, n] : state_names)
    if (name == n) return s;
  throw DbError("unknown run state '" + std::string(name) +
                "' (expected planned, submitted, running, finished, stopped_early or failed)");
}

bool is_final(RunState state) { return state == RunState::finished || state == RunState::stopped_early; }

bool is_allowed_transition(RunState from, RunState to) {
  using S = RunState;
  switch (from) {
    case S::planned:
      return to == S::submitted || to == S::failed;
    case S::submitted:
    case S::running:
      // A lost job is submitted again; a job may end before the monitor ever saw it running.
      return to == S::submitted || to == S::running || to == S::finished || to == S::stopped_early ||
             to == S::failed;
    case S::failed:
      return to == S::submitted;  // a retry, counted as one more attempt
    case S::finished:
    case S::stopped_early:
      return false;
  }
  return false;
}

const char* to_string(JournalMode mode) {
  switch (mode) {
    case JournalMode::automatic: return "auto";
    case JournalMode::wal: return "wal";
    case JournalMode::rollback: return "rollback";
  }
  return "unknown";
}

JournalMode journal_mode_from_string(std::string_view name) {
  if (name == "auto" || name == "automatic") return JournalMode::automatic;
  if (name == "wal") return JournalMode::wal;
  if (name == "rollback" || name == "delete") return JournalMode::rollback;
  throw DbError("unknown journal mode '" + std::string(name) + "' (expected auto, wal or rollback)");
}


}  // namespace deflect::db
