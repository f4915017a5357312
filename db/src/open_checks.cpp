// Checks made when a database is opened: how to name it to SQLite, and whether it is intact.
#include "deflect/db/errors.hpp"
#include "deflect/db/store.hpp"
#include "detail/schema.hpp"
#include "detail/statement.hpp"

#include <cctype>

#include <filesystem>
#include <fstream>

namespace deflect::db::detail {

namespace {

std::string uri_escaped(const std::string& path) {
  static const char* hex = "0123456789ABCDEF";
  std::string out;
  for (unsigned char c : path) {
    if (std::isalnum(c) || c == '/' || c == '.' || c == '-' || c == '_' || c == '~') {
      out += static_cast<char>(c);
    } else {
      out += '%';
      out += hex[c >> 4];
      out += hex[c & 15];
    }
  }
  return out;
}

}  // namespace

std::string damaged_message(const std::string& path, const std::string& what) {
  return path + ": the database is damaged (" + what +
         "; truncated or overwritten?): restore it from a copy, or save what is left with `sqlite3 " + path +
         " .recover`";
}

std::string open_name(const std::string& path, bool read_only) {
  if (path == ":memory:") return path;
  namespace fs = std::filesystem;
  const fs::path absolute = fs::absolute(path);
  const std::string uri = "file:" + uri_escaped(absolute.string());
  if (!read_only) return uri;
  std::error_code ec;
  // Bytes 18 and 19 of the SQLite header are 2 in WAL mode.
  std::ifstream in(absolute, std::ios::binary);
  char header[20] = {};
  const bool wal_mode = in.read(header, sizeof header) && header[18] == 2 && header[19] == 2;
  const bool no_connection = !fs::exists(absolute.string() + "-wal", ec);
  return uri + (wal_mode && no_connection ? "?mode=ro&immutable=1" : "?mode=ro");
}

void check_intact(sqlite3* db, const std::string& path, int schema_version) {
  try {
    Statement check(db, "PRAGMA quick_check(1)");
    if (check.step() && check.text(0) != "ok") throw DbError(damaged_message(path, check.text(0)));
  } catch (const NotADeflectDbError&) {
    throw;
  } catch (const DbError& e) {
    const std::string message = e.what();
    if (message.rfind(path + ": the database is damaged", 0) == 0) throw;
    throw DbError(damaged_message(path, message));
  }
  if (schema_version != Store::current_schema_version) return;  // an older schema is migrated first
  for (const char* table : {"meta", "campaigns", "phases", "scans", "runs", "run_events", "metrics", "history",
                            "metrics_at_time", "fits", "writer_lock"}) {
    Statement s(db, "SELECT count(*) FROM sqlite_master WHERE type = 'table' AND name = ?1");
    s.bind(1, std::string_view(table));
    s.step();
    if (s.integer(0) == 0) throw DbError(damaged_message(path, std::string("the table '") + table + "' is missing"));
  }
}

}  // namespace deflect::db::detail
