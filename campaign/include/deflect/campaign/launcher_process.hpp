#pragma once
// Identifying local processes across campaign restarts (Linux /proc). A pid alone can be reused
// by an unrelated process, so a job is (host, boot id, pid, start time in clock ticks since boot).
#include <cstdint>
#include <optional>
#include <string>

namespace deflect::campaign {

[[nodiscard]] std::string this_host_name();
/// /proc/sys/kernel/random/boot_id ("" where absent): changes at every boot.
[[nodiscard]] std::string this_boot_id();

struct ProcessStat {
  char state = '?';             // R, S, D, Z (zombie: exited, not yet reaped), T, ...
  std::int64_t start_ticks = 0; // field 22 of /proc/<pid>/stat: start time, clock ticks since boot
};
/// Empty when the process does not exist.
[[nodiscard]] std::optional<ProcessStat> read_process_stat(std::int64_t pid);
/// The command line with arguments separated by spaces ("" when unreadable).
[[nodiscard]] std::string process_command_line(std::int64_t pid);

}  // namespace deflect::campaign
