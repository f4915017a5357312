#pragma once
// The state behind a Store, shared by the store_*.cpp files.
#include "deflect/db/store.hpp"

#include "detail/statement.hpp"

#include <sqlite3.h>

#include <cstdint>
#include <map>
#include <optional>
#include <string>
#include <vector>

namespace deflect::db {

namespace detail {
/// Device and inode of a file: what stays the same across renames of it or of a folder above it.
struct FileIdentity {
  std::uint64_t device = 0, inode = 0;
  bool operator==(const FileIdentity&) const = default;
};
}  // namespace detail

struct Store::Impl {
  sqlite3* db = nullptr;
  std::string path;
  bool memory = false;
  bool read_only = false;
  JournalMode journal = JournalMode::rollback;
  int transaction_depth = 0;
  bool lock_held = false;
  WriterLockInfo own_lock;
  std::optional<detail::FileIdentity> identity;  // the file as opened (check_file_in_place)
  std::map<std::int64_t, std::vector<std::string>> axes_of_campaign;  // cache; axes never change

  Impl() = default;
  Impl(const Impl&) = delete;
  Impl& operator=(const Impl&) = delete;
  ~Impl() { sqlite3_close_v2(db); }

  /// Refuses a mutation on a read-only store or without the writer lock.
  void require_writer(const char* what) const;
  /// The axis names of a campaign (NotFoundError when there is no such campaign).
  const std::vector<std::string>& axes(std::int64_t campaign_id);
};

namespace detail {
[[nodiscard]] double now_unix_s();
/// This process as the writer lock records it.
[[nodiscard]] WriterLockInfo this_process();
/// The file at `path` now; nullopt when there is none.
[[nodiscard]] std::optional<FileIdentity> file_identity(const std::string& path);
/// Test hook for torn writes: with DEFLECT_DB_FAULT=commit:<n> in the environment the process kills
/// itself (SIGKILL, like a power cut) inside its n-th write transaction, after every statement of it
/// ran and before COMMIT. Without the variable this is one comparison.
void fault_point_before_commit();
}  // namespace detail

}  // namespace deflect::db
