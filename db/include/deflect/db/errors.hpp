#pragma once
// Every failure of the store is a DbError; the subclasses are the cases a caller may handle.
#include <cstdint>
#include <stdexcept>
#include <string>

namespace deflect::db {

class DbError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

/// The file exists but is not a deflect database (another SQLite file, or not SQLite at all).
class NotADeflectDbError : public DbError {
 public:
  using DbError::DbError;
};

/// The database was written by a newer deflect (schema version above ours); we refuse to touch it.
class SchemaTooNewError : public DbError {
 public:
  SchemaTooNewError(const std::string& message, int found, int supported)
      : DbError(message), found_version(found), supported_version(supported) {}
  int found_version;
  int supported_version;
};

/// Another live campaign process holds the writer lock.
class LockedError : public DbError {
 public:
  LockedError(const std::string& message, std::int64_t holder_pid, std::string holder_host)
      : DbError(message), pid(holder_pid), host(std::move(holder_host)) {}
  std::int64_t pid;
  std::string host;
};

/// The call would break the storage contract: a transition that is not allowed, a change to a
/// finished run, parameters that do not match the campaign's axes.
class ContractError : public DbError {
 public:
  using DbError::DbError;
};

/// A run with exactly these parameter values already exists in the campaign.
class DuplicateRunError : public ContractError {
 public:
  DuplicateRunError(const std::string& message, std::int64_t existing)
      : ContractError(message), existing_run_id(existing) {}
  std::int64_t existing_run_id;
};

/// The file system failed under the database: the disk is full (or a quota or file size limit was
/// hit), an I/O error, or the file is no longer where it was opened. what() names the file, the SQL
/// that failed and the cause; cause() is the part after the file name. Nothing of the failed
/// transaction was kept, so the command can simply be run again once the fault is gone.
class StorageError : public DbError {
 public:
  StorageError(const std::string& file, const std::string& cause)
      : DbError(file.empty() ? cause : file + ": " + cause), cause_(cause) {}
  [[nodiscard]] const std::string& cause() const { return cause_; }

 private:
  std::string cause_;
};

/// Something is missing: no campaign, run or scan with that id or name.
class NotFoundError : public DbError {
 public:
  using DbError::DbError;
};

}  // namespace deflect::db
