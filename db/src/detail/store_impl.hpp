#pragma once
// The state behind a Store, shared by the store_*.cpp files.
#include "deflect/db/store.hpp"

#include "detail/statement.hpp"

#include <sqlite3.h>

#include <map>
#include <string>
#include <vector>

namespace deflect::db {

struct Store::Impl {
  sqlite3* db = nullptr;
  std::string path;
  bool memory = false;
  bool read_only = false;
  JournalMode journal = JournalMode::rollback;
  int transaction_depth = 0;
  bool lock_held = false;
  WriterLockInfo own_lock;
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
}  // namespace detail

}  // namespace deflect::db
