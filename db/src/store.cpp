// Opening a database (checks, journal mode, migration) and transactions.
#include "deflect/db/store.hpp"

#include "deflect/version.hpp"
#include "detail/schema.hpp"
#include "detail/statement.hpp"
#include "detail/store_impl.hpp"

#include <signal.h>
#include <sys/stat.h>
#include <unistd.h>

#include <chrono>
#include <cstdlib>
#include <filesystem>
#include <nlohmann/json.hpp>

namespace deflect::db {

namespace detail {
double now_unix_s() {
  using namespace std::chrono;
  return duration<double>(system_clock::now().time_since_epoch()).count();
}

std::optional<FileIdentity> file_identity(const std::string& path) {
  struct stat info {};
  if (::stat(path.c_str(), &info) != 0) return std::nullopt;
  return FileIdentity{static_cast<std::uint64_t>(info.st_dev), static_cast<std::uint64_t>(info.st_ino)};
}

void fault_point_before_commit() {
  static const long wanted = [] {
    const char* value = std::getenv("DEFLECT_DB_FAULT");
    const std::string spec = value ? value : "";
    return spec.rfind("commit:", 0) == 0 ? std::strtol(spec.c_str() + 7, nullptr, 10) : 0L;
  }();
  static long commits = 0;
  if (wanted > 0 && ++commits == wanted) ::kill(::getpid(), SIGKILL);
}
}  // namespace detail

void Store::Impl::require_writer(const char* what) const {
  if (read_only) throw ContractError(std::string(what) + ": the database " + path + " is open read-only");
  if (!lock_held)
    throw ContractError(std::string(what) + ": this process does not hold the writer lock of " + path +
                        " (only the campaign process writes the database)");
}

const std::vector<std::string>& Store::Impl::axes(std::int64_t campaign_id) {
  if (const auto it = axes_of_campaign.find(campaign_id); it != axes_of_campaign.end()) return it->second;
  detail::Statement s(db, "SELECT axis_names_json FROM campaigns WHERE id = ?1");
  s.bind(1, campaign_id);
  if (!s.step()) throw NotFoundError("no campaign with id " + std::to_string(campaign_id) + " in " + path);
  auto names = nlohmann::json::parse(s.text(0)).get<std::vector<std::string>>();
  return axes_of_campaign.emplace(campaign_id, std::move(names)).first->second;
}

namespace {

JournalMode apply_journal_mode(sqlite3* db, const std::string& path, JournalMode wanted) {
  if (wanted == JournalMode::automatic)
    wanted = detail::on_network_file_system(path) ? JournalMode::rollback : JournalMode::wal;
  const char* pragma = wanted == JournalMode::wal ? "PRAGMA journal_mode = WAL" : "PRAGMA journal_mode = DELETE";
  detail::Statement s(db, pragma);
  const std::string got = s.step() ? s.text(0) : "";
  if ((wanted == JournalMode::wal) != (got == "wal"))
    throw DbError(path + ": could not set journal_mode " + to_string(wanted) + " (SQLite answered '" + got + "')");
  return wanted;
}

JournalMode read_journal_mode(sqlite3* db) {
  detail::Statement s(db, "PRAGMA journal_mode");
  return (s.step() && s.text(0) == "wal") ? JournalMode::wal : JournalMode::rollback;
}

// Checks that an opened file is ours (or empty) before anything is written to it.
void check_is_deflect(sqlite3* db, const std::string& path, bool& empty, int& version) {
  try {
    empty = detail::has_no_tables(db);
  } catch (const NotADeflectDbError&) {
    throw NotADeflectDbError(path + ": not a deflect database (not an SQLite file at all)");
  } catch (const DbError& e) {
    throw DbError(detail::damaged_message(path, e.what()));  // e.g. a file cut short inside its schema
  }
  version = detail::user_version(db);
  if (empty) return;
  if (detail::application_id(db) != detail::deflect_application_id)
    throw NotADeflectDbError(path + ": not a deflect database (an SQLite file of another application; "
                                    "application_id is not 'dflt')");
  if (version > Store::current_schema_version)
    throw SchemaTooNewError(path + ": written with schema version " + std::to_string(version) +
                                ", but this deflect reads versions up to " +
                                std::to_string(Store::current_schema_version) + "; use a newer deflect",
                            version, Store::current_schema_version);
}

}  // namespace

Store Store::open(const std::string& path, const OpenOptions& options) {
  auto impl = std::make_unique<Impl>();
  impl->path = path;
  impl->memory = path == ":memory:";
  impl->read_only = options.read_only;
  std::error_code ec;
  if (!impl->memory && std::filesystem::is_directory(path, ec))
    throw NotFoundError(path + ": is a folder; --db names the database file (e.g. " +
                        (std::filesystem::path(path) / "campaign.sqlite").string() + ")");
  const bool exists = impl->memory || std::filesystem::exists(path, ec);
  if (!exists && (options.read_only || !options.create)) throw NotFoundError(path + ": no such database");
  // Only `campaign new` (create) may turn an empty file into a database; anything else would write a
  // schema into a file that was never ours.
  if (!impl->memory && exists && (!options.create || options.read_only) && std::filesystem::file_size(path, ec) == 0 &&
      !ec)
    throw NotADeflectDbError(path + ": an empty file, not a deflect database (create one with `deflect campaign new "
                                    "CONFIG --db " + path + "`)");
  const int flags = options.read_only ? SQLITE_OPEN_READONLY : (SQLITE_OPEN_READWRITE | SQLITE_OPEN_CREATE);
  const int code = sqlite3_open_v2(detail::open_name(path, options.read_only).c_str(), &impl->db,
                                   flags | SQLITE_OPEN_URI, nullptr);
  if (code != SQLITE_OK) detail::throw_sqlite(impl->db, code, "opening " + path);
  sqlite3_extended_result_codes(impl->db, 1);
  sqlite3_busy_timeout(impl->db, options.busy_timeout_ms);

  bool empty = false;
  int version = 0;
  check_is_deflect(impl->db, path, empty, version);
  if (!empty) detail::check_intact(impl->db, path, version);
  if (options.read_only) {
    if (empty) throw NotADeflectDbError(path + ": not a deflect database (it has no tables)");
    if (version < current_schema_version)
      throw DbError(path + ": schema version " + std::to_string(version) + " is older than this deflect's " +
                    std::to_string(current_schema_version) +
                    "; open it once read-write (deflect campaign run/status) to migrate it");
    impl->journal = read_journal_mode(impl->db);
  } else {
    impl->journal = impl->memory ? JournalMode::rollback : apply_journal_mode(impl->db, path, options.journal);
    detail::exec(impl->db, "PRAGMA synchronous = FULL");
  }
  detail::exec(impl->db, "PRAGMA foreign_keys = ON");

  Store store(std::move(impl));
  if (!options.read_only && version < current_schema_version) {
    // The whole migration is one transaction: a crash leaves the old version intact.
    try {
      detail::exec(store.impl_->db, "BEGIN IMMEDIATE");
      try {
        const std::string created_by = std::string("deflect ") + version_string + " (" + git_revision + ")";
        detail::migrate(store.impl_->db, empty ? 0 : version, current_schema_version, created_by);
        detail::exec(store.impl_->db, "COMMIT");
      } catch (...) {
        // After SQLITE_FULL or an I/O error SQLite may have rolled back already; a failing ROLLBACK
        // must not replace the error that says why.
        sqlite3_exec(store.impl_->db, "ROLLBACK", nullptr, nullptr, nullptr);
        throw;
      }
    } catch (const DbError& e) {
      // A database this call created is removed again: a failed `campaign new` leaves no empty file.
      if (!exists) {
        sqlite3_close(store.impl_->db);
        store.impl_->db = nullptr;
        for (const char* suffix : {"", "-wal", "-shm", "-journal"}) std::filesystem::remove(path + suffix, ec);
      }
      const char* doing = empty ? "cannot create the database: " : "cannot migrate the database: ";
      if (const auto* storage = dynamic_cast<const StorageError*>(&e)) throw StorageError(path, doing + storage->cause());
      throw DbError(path + ": " + doing + e.what());
    }
  }
  store.impl_->identity = detail::file_identity(path);
  if (!options.read_only && options.writer_lock) store.acquire_writer_lock(options.stale_lock_after_s);
  return store;
}

void Store::check_file_in_place() const {
  if (impl_->memory || impl_->read_only) return;
  // SQLite keeps writing to the open file wherever it went (a renamed folder, an unlinked file), while
  // everything deflect writes beside it (run folders) goes by path: the two would part ways.
  const auto now = detail::file_identity(impl_->path);
  if (!now || (impl_->identity && *now != *impl_->identity)) {
    throw StorageError(impl_->path,
                       std::string(now ? "is now another file than the one opened"
                                       : "is no longer there (the file, or a folder above it, was moved or deleted, "
                                         "or its disk went away)") +
                           " while deflect had it open; nothing more was written to it. Put it back and run the "
                           "command again");
  }
}

Store Store::open_memory() { return open(":memory:"); }

Store::Store(std::unique_ptr<Impl> impl) : impl_(std::move(impl)) {}
Store::Store(Store&&) noexcept = default;
Store& Store::operator=(Store&& other) noexcept {
  if (this != &other) {
    if (impl_ && impl_->lock_held) {
      try {
        release_writer_lock();
      } catch (...) {  // the lock row goes stale and is taken over later; never throw here
      }
    }
    impl_ = std::move(other.impl_);
  }
  return *this;
}
Store::~Store() {
  if (impl_ && impl_->lock_held) {
    try {
      release_writer_lock();
    } catch (...) {  // as above: a stale lock is recognised by the next opener
    }
  }
}

const std::string& Store::path() const { return impl_->path; }
bool Store::is_memory() const { return impl_->memory; }
bool Store::is_read_only() const { return impl_->read_only; }
int Store::schema_version() const { return detail::user_version(impl_->db); }
JournalMode Store::journal_mode() const { return impl_->journal; }
sqlite3* Store::native_handle() const { return impl_->db; }

std::string Store::deflect_version_created() const {
  detail::Statement s(impl_->db, "SELECT value FROM meta WHERE key = 'created_by'");
  return s.step() ? s.text(0) : "";
}

// --- transactions -------------------------------------------------------------------------------

Store::Transaction::Transaction(Store& store) : store_(&store), depth_(store.impl_->transaction_depth) {
  auto* db = store.impl_->db;
  if (depth_ == 0) {
    store.check_file_in_place();  // a stat() per write transaction; none of these is in a hot loop
    detail::exec(db, store.impl_->read_only ? "BEGIN" : "BEGIN IMMEDIATE");
  } else
    detail::exec(db, "SAVEPOINT deflect_" + std::to_string(depth_));
  ++store.impl_->transaction_depth;
}

Store::Transaction::Transaction(Transaction&& other) noexcept
    : store_(other.store_), depth_(other.depth_), done_(other.done_) {
  other.done_ = true;
}

void Store::Transaction::commit() {
  if (done_) throw ContractError("transaction committed twice");
  auto* db = store_->impl_->db;
  if (depth_ == 0) {
    if (!store_->impl_->read_only) detail::fault_point_before_commit();
    detail::exec(db, "COMMIT");
  } else
    detail::exec(db, "RELEASE deflect_" + std::to_string(depth_));
  done_ = true;
  --store_->impl_->transaction_depth;
}

Store::Transaction::~Transaction() {
  if (done_) return;
  auto* db = store_->impl_->db;
  try {
    if (depth_ == 0) {
      detail::exec(db, "ROLLBACK");
    } else {
      const std::string name = "deflect_" + std::to_string(depth_);
      detail::exec(db, "ROLLBACK TO " + name + "; RELEASE " + name);
    }
  } catch (...) {  // SQLite already rolled back (e.g. after SQLITE_FULL); nothing more to undo
  }
  --store_->impl_->transaction_depth;
}

Store::Transaction Store::transaction() { return Transaction(*this); }

}  // namespace deflect::db
