#pragma once
// A thin RAII layer over the SQLite C API: one Statement per prepared query, errors turned into
// DbError with the SQL and SQLite's message. Internal to deflect::db.
#include "deflect/db/errors.hpp"

#include <sqlite3.h>

#include <cstdint>
#include <optional>
#include <string>
#include <string_view>

namespace deflect::db::detail {

[[noreturn]] void throw_sqlite(sqlite3* db, int code, std::string_view what);

/// Runs one or more statements that return no rows.
void exec(sqlite3* db, const std::string& sql);

class Statement {
 public:
  Statement(sqlite3* db, std::string_view sql);
  Statement(const Statement&) = delete;
  Statement& operator=(const Statement&) = delete;
  ~Statement();

  // Binding is 1-based like SQLite's. Empty optionals bind NULL; NaN and inf bind NULL too, as
  // SQL has no such numbers and "not computable" reads as NULL.
  Statement& bind(int index, double value);
  Statement& bind(int index, std::int64_t value);
  Statement& bind(int index, int value) { return bind(index, static_cast<std::int64_t>(value)); }
  Statement& bind(int index, std::string_view value);
  Statement& bind(int index, const char* value) { return bind(index, std::string_view(value)); }
  Statement& bind(int index, const std::string& value) { return bind(index, std::string_view(value)); }
  Statement& bind(int index, const std::optional<double>& value);
  Statement& bind(int index, const std::optional<std::int64_t>& value);
  Statement& bind_null(int index);

  /// Advances to the next row; false when done. Throws DbError (ContractError for constraint
  /// violations) on failure.
  bool step();
  /// Steps a statement that returns no rows.
  void run();
  void reset();

  [[nodiscard]] bool is_null(int column) const;
  [[nodiscard]] double real(int column) const;
  [[nodiscard]] std::int64_t integer(int column) const;
  [[nodiscard]] std::string text(int column) const;  ///< "" for NULL
  [[nodiscard]] std::optional<double> optional_real(int column) const;
  [[nodiscard]] std::optional<std::int64_t> optional_integer(int column) const;
  [[nodiscard]] int column_count() const;
  [[nodiscard]] std::string column_name(int column) const;

  /// The SQLite result code of the last failed step (SQLITE_CONSTRAINT_UNIQUE, ...).
  [[nodiscard]] int last_error() const { return last_error_; }

 private:
  sqlite3* db_;
  sqlite3_stmt* stmt_ = nullptr;
  std::string sql_;
  int last_error_ = SQLITE_OK;
};

/// Double-quotes an SQL identifier (internal quotes doubled).
[[nodiscard]] std::string quote_identifier(std::string_view name);

}  // namespace deflect::db::detail
