#pragma once
// The schema of a deflect database, version by version, and the checks made on open.
#include <sqlite3.h>

#include <cstdint>
#include <string>
#include <string_view>
#include <vector>

namespace deflect::db::detail {

/// PRAGMA application_id of every deflect database: "dflt" in ASCII.
inline constexpr std::int32_t deflect_application_id = 0x64666c74;

[[nodiscard]] int user_version(sqlite3* db);
[[nodiscard]] std::int32_t application_id(sqlite3* db);
/// True for a file with no tables at all (a new or zero-length file).
[[nodiscard]] bool has_no_tables(sqlite3* db);

/// Applies the migrations from `from` (0: empty file) up to `to`, in the caller's transaction,
/// and stamps application_id, user_version and the meta table.
void migrate(sqlite3* db, int from, int to, std::string_view deflect_version);

/// The unique index over a campaign's parameter columns, scoped to its search runs (rerun_of IS
/// NULL): one parameter set, one search run; re-runs repeat parameters on purpose.
void create_parameter_index(sqlite3* db, std::int64_t campaign_id, const std::vector<std::string>& axes);

/// Names of the fixed columns of runs; an axis may not take one of them.
[[nodiscard]] bool is_fixed_run_column(std::string_view name);
/// [A-Za-z_][A-Za-z0-9_]* and at most 64 characters.
[[nodiscard]] bool is_valid_axis_name(std::string_view name);

/// True when `path`'s folder lies on a network file system (NFS, SMB/CIFS, Lustre, GPFS, ...),
/// where WAL's shared-memory index is unsafe.
[[nodiscard]] bool on_network_file_system(const std::string& path);

}  // namespace deflect::db::detail

namespace deflect::db::detail {

/// The name to hand sqlite3_open_v2 (with SQLITE_OPEN_URI): `path` as a file: URI. A read-only open of a
/// WAL database with no -wal beside it (so no connection is open: SQLite deletes the -wal when the last
/// one closes) adds immutable=1. Otherwise SQLite's read-only connection creates a -wal and -shm it
/// cannot remove again, and in a folder it may not write it cannot open the database at all ("attempt
/// to write a readonly database"). A writer that starts meanwhile writes into its new -wal, not into
/// the file the immutable reader reads, until a checkpoint (after ~1000 pages).
[[nodiscard]] std::string open_name(const std::string& path, bool read_only);

/// Refuses a damaged database with a message naming the file and a way out: PRAGMA quick_check
/// (cheap at campaign sizes), and at the current schema version, every table of the schema.
void check_intact(sqlite3* db, const std::string& path, int schema_version);

/// "PATH: the database is damaged (WHAT; truncated or overwritten?): restore it from a copy, ...".
[[nodiscard]] std::string damaged_message(const std::string& path, const std::string& what);

}  // namespace deflect::db::detail
