// The writer lock: one row (id = 1) of the writer_lock table naming the campaign process that
// writes the database. Why a row rather than an fcntl() lock, see docs/db.md: a row works on
// every file system (fcntl locks are unreliable over NFS), survives in the file for `campaign
// status` to show, names the holder's host as well as its pid, and cannot be dropped by accident
// (POSIX drops all of a process's fcntl locks on a file when any descriptor of it is closed).
#include "deflect/db/store.hpp"

#include "detail/statement.hpp"
#include "detail/store_impl.hpp"

#include <signal.h>
#include <unistd.h>

#include <cerrno>
#include <climits>
#include <cmath>
#include <fstream>
#include <sstream>

namespace deflect::db {

namespace detail {

namespace {

std::string host_name() {
  char name[HOST_NAME_MAX + 1] = {};
  if (gethostname(name, sizeof name - 1) != 0) return "unknown";
  return name;
}

// Field 22 of /proc/<pid>/stat: the start time in clock ticks since boot. With the pid it
// identifies a process uniquely, so a recycled pid is not mistaken for the lock holder.
std::string process_start_of(std::int64_t pid) {
  std::ifstream stat("/proc/" + std::to_string(pid) + "/stat");
  std::string line;
  if (!std::getline(stat, line)) return "";
  const auto paren = line.rfind(')');  // the command name may hold spaces and parentheses
  if (paren == std::string::npos) return "";
  std::istringstream fields(line.substr(paren + 2));
  std::string field;
  for (int i = 3; i <= 22 && fields >> field; ++i)
    if (i == 22) return field;
  return "";
}

bool process_alive(std::int64_t pid, const std::string& recorded_start) {
  if (pid <= 0) return false;
  if (kill(static_cast<pid_t>(pid), 0) != 0 && errno != EPERM) return false;
  if (recorded_start.empty()) return true;
  const std::string start = process_start_of(pid);
  return start.empty() || start == recorded_start;
}

}  // namespace

WriterLockInfo this_process() {
  WriterLockInfo me;
  me.pid = static_cast<std::int64_t>(getpid());
  me.host = host_name();
  me.process_start = process_start_of(me.pid);
  return me;
}

}  // namespace detail

std::optional<WriterLockInfo> Store::writer_lock() const {
  detail::Statement s(impl_->db,
                      "SELECT pid, host, process_start, acquired_at_unix_s, heartbeat_at_unix_s FROM writer_lock "
                      "WHERE id = 1");
  if (!s.step()) return std::nullopt;
  WriterLockInfo info;
  info.pid = s.integer(0);
  info.host = s.text(1);
  info.process_start = s.text(2);
  info.acquired_at_unix_s = s.real(3);
  info.heartbeat_at_unix_s = s.real(4);
  return info;
}

bool Store::holds_writer_lock() const { return impl_->lock_held; }

void Store::acquire_writer_lock(double stale_after_s) {
  if (impl_->read_only) throw ContractError(impl_->path + ": a read-only store cannot take the writer lock");
  if (impl_->lock_held) return;
  auto tx = transaction();  // BEGIN IMMEDIATE: two processes cannot both see the row absent
  WriterLockInfo me = detail::this_process();
  me.acquired_at_unix_s = me.heartbeat_at_unix_s = detail::now_unix_s();
  if (const auto holder = writer_lock()) {
    const bool same_host = holder->host == me.host;
    const double age_s = me.heartbeat_at_unix_s - holder->heartbeat_at_unix_s;
    const bool alive = same_host ? detail::process_alive(holder->pid, holder->process_start) : age_s < stale_after_s;
    if (alive) {
      std::ostringstream message;
      message << impl_->path << ": another campaign process writes this database: pid " << holder->pid << " on host "
              << holder->host << " (last heartbeat " << std::lround(age_s) << " s ago). Stop it first";
      if (!same_host) message << ", or, if that host is gone, wait until its heartbeat is " << stale_after_s << " s old";
      throw LockedError(message.str(), holder->pid, holder->host);
    }
  }
  detail::Statement s(impl_->db,
                      "INSERT OR REPLACE INTO writer_lock (id, pid, host, process_start, acquired_at_unix_s, "
                      "heartbeat_at_unix_s) VALUES (1, ?1, ?2, ?3, ?4, ?5)");
  s.bind(1, me.pid).bind(2, me.host).bind(3, me.process_start).bind(4, me.acquired_at_unix_s);
  s.bind(5, me.heartbeat_at_unix_s).run();
  tx.commit();
  impl_->own_lock = me;
  impl_->lock_held = true;
}

void Store::heartbeat() {
  if (!impl_->lock_held) throw ContractError(impl_->path + ": heartbeat without the writer lock");
  auto tx = transaction();
  detail::Statement s(impl_->db,
                      "UPDATE writer_lock SET heartbeat_at_unix_s = ?1 WHERE id = 1 AND pid = ?2 AND host = ?3 AND "
                      "process_start = ?4");
  s.bind(1, detail::now_unix_s()).bind(2, impl_->own_lock.pid).bind(3, impl_->own_lock.host);
  s.bind(4, impl_->own_lock.process_start).run();
  const bool still_ours = sqlite3_changes(impl_->db) == 1;
  tx.commit();
  if (!still_ours) {
    impl_->lock_held = false;
    const auto holder = writer_lock();
    throw LockedError(impl_->path + ": the writer lock was taken over by " +
                          (holder ? "pid " + std::to_string(holder->pid) + " on host " + holder->host : "nobody") +
                          "; this process must stop writing",
                      holder ? holder->pid : 0, holder ? holder->host : "");
  }
}

void Store::release_writer_lock() {
  if (!impl_->lock_held) return;
  impl_->lock_held = false;
  detail::Statement s(impl_->db, "DELETE FROM writer_lock WHERE id = 1 AND pid = ?1 AND host = ?2 AND process_start = ?3");
  s.bind(1, impl_->own_lock.pid).bind(2, impl_->own_lock.host).bind(3, impl_->own_lock.process_start).run();
}

}  // namespace deflect::db
