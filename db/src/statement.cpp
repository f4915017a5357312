#include "detail/statement.hpp"

#include <cmath>

namespace deflect::db::detail {

namespace {

// What a user can do about a failure of the file system under the database; empty for other codes.
std::string storage_hint(int code) {
  if (code == SQLITE_READONLY_DBMOVED)
    return "the database file was moved or deleted while it was open: put it back and run the command again";
  // SQLite says SQLITE_FULL only for ENOSPC; a write past a quota or file size limit is "disk I/O
  // error" (SQLITE_IOERR_WRITE), and the errno is gone by the time the error comes back.
  if (code == SQLITE_IOERR_WRITE)
    return "a write failed: is the disk full, or over a quota or file size limit? Free space and run the "
           "command again";
  switch (code & 0xff) {
    case SQLITE_FULL:
      return "is the disk full, or over a quota or file size limit? Free space and run the command again";
    case SQLITE_IOERR:
      return "the disk or file system failed (a removed drive, a lost network mount?); run the command again "
             "once it is back";
    case SQLITE_CANTOPEN:
      return "a file beside the database cannot be opened (is its folder gone?); run the command again once it is "
             "back";
    default:
      return "";
  }
}

// A storage failure names the database file (SQLite's own messages never do) and what to do.
[[noreturn]] void throw_classified(sqlite3* db, int code, const std::string& message) {
  if (const std::string hint = storage_hint(code); !hint.empty()) {
    const char* file = db ? sqlite3_db_filename(db, "main") : nullptr;
    throw StorageError(file ? file : "", message + " (" + hint + ")");
  }
  if ((code & 0xff) == SQLITE_CONSTRAINT) throw ContractError(message);
  if (code == SQLITE_NOTADB) throw NotADeflectDbError(message);
  throw DbError(message);
}

}  // namespace

void throw_sqlite(sqlite3* db, int code, std::string_view what) {
  throw_classified(db, code,
                   std::string(what) + ": " + (db ? sqlite3_errmsg(db) : sqlite3_errstr(code)) + " (SQLite code " +
                       std::to_string(code) + ")");
}

void exec(sqlite3* db, const std::string& sql) {
  char* error = nullptr;
  const int code = sqlite3_exec(db, sql.c_str(), nullptr, nullptr, &error);
  if (code != SQLITE_OK) {
    std::string message = error ? error : sqlite3_errstr(code);
    sqlite3_free(error);
    throw_classified(db, code, "SQL failed: " + sql.substr(0, 120) + ": " + message);
  }
}

Statement::Statement(sqlite3* db, std::string_view sql) : db_(db), sql_(sql) {
  const int code = sqlite3_prepare_v2(db, sql_.c_str(), static_cast<int>(sql_.size()), &stmt_, nullptr);
  if (code != SQLITE_OK) throw_sqlite(db, code, "preparing " + sql_.substr(0, 160));
}

Statement::~Statement() { sqlite3_finalize(stmt_); }

namespace {
void check_bind(sqlite3* db, int code, const std::string& sql) {
  if (code != SQLITE_OK) throw_sqlite(db, code, "binding a value of " + sql.substr(0, 120));
}
}  // namespace

Statement& Statement::bind(int index, double value) {
  if (!std::isfinite(value)) return bind_null(index);
  check_bind(db_, sqlite3_bind_double(stmt_, index, value), sql_);
  return *this;
}
Statement& Statement::bind(int index, std::int64_t value) {
  check_bind(db_, sqlite3_bind_int64(stmt_, index, value), sql_);
  return *this;
}
Statement& Statement::bind(int index, std::string_view value) {
  check_bind(db_, sqlite3_bind_text(stmt_, index, value.data(), static_cast<int>(value.size()), SQLITE_TRANSIENT),
             sql_);
  return *this;
}
Statement& Statement::bind(int index, const std::optional<double>& value) {
  return value ? bind(index, *value) : bind_null(index);
}
Statement& Statement::bind(int index, const std::optional<std::int64_t>& value) {
  return value ? bind(index, *value) : bind_null(index);
}
Statement& Statement::bind_null(int index) {
  check_bind(db_, sqlite3_bind_null(stmt_, index), sql_);
  return *this;
}

bool Statement::step() {
  const int code = sqlite3_step(stmt_);
  if (code == SQLITE_ROW) return true;
  if (code == SQLITE_DONE) return false;
  last_error_ = sqlite3_extended_errcode(db_);
  sqlite3_reset(stmt_);
  throw_sqlite(db_, last_error_, "running " + sql_.substr(0, 160));
}

void Statement::run() {
  while (step()) {
  }
  sqlite3_reset(stmt_);
}

void Statement::reset() {
  sqlite3_reset(stmt_);
  sqlite3_clear_bindings(stmt_);
}

bool Statement::is_null(int column) const { return sqlite3_column_type(stmt_, column) == SQLITE_NULL; }
double Statement::real(int column) const { return sqlite3_column_double(stmt_, column); }
std::int64_t Statement::integer(int column) const { return sqlite3_column_int64(stmt_, column); }
std::string Statement::text(int column) const {
  const auto* bytes = sqlite3_column_text(stmt_, column);
  if (!bytes) return {};
  return std::string(reinterpret_cast<const char*>(bytes), static_cast<std::size_t>(sqlite3_column_bytes(stmt_, column)));
}
std::optional<double> Statement::optional_real(int column) const {
  if (is_null(column)) return std::nullopt;
  return real(column);
}
std::optional<std::int64_t> Statement::optional_integer(int column) const {
  if (is_null(column)) return std::nullopt;
  return integer(column);
}
int Statement::column_count() const { return sqlite3_column_count(stmt_); }
std::string Statement::column_name(int column) const { return sqlite3_column_name(stmt_, column); }

std::string quote_identifier(std::string_view name) {
  std::string out = "\"";
  for (char c : name) {
    if (c == '"') out += '"';
    out += c;
  }
  return out + "\"";
}

}  // namespace deflect::db::detail
