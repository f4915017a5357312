#pragma once
// deflect::db::Store — the campaign database (docs/db.md has the schema and the contract).
//
// The contract, checked by tests/db over a file database and the in-memory twin alike:
//  * a database carries a schema version (PRAGMA user_version plus the meta table); an older
//    one is migrated on open, a newer one is refused (SchemaTooNewError), a foreign SQLite file
//    is refused (NotADeflectDbError) and never modified;
//  * runs move planned → submitted → running → finished | stopped_early | failed; a failed or
//    lost (submitted/running) run may be submitted again, which counts one more attempt;
//    finished and stopped_early runs are immutable (ContractError on any change);
//  * each parameter set is unique among a campaign's search runs, and a re-run scan holds at most
//    one re-run of each run (DuplicateRunError);
//  * every public mutating call is one transaction (or joins the caller's Transaction as a
//    savepoint), so the file is never left half-written;
//  * one writer: a campaign process takes the writer lock (a row in the database with pid, host
//    and heartbeat); a second one is refused with LockedError naming the first's pid and host.
// A Store is used from one thread at a time.
#include "deflect/db/errors.hpp"
#include "deflect/db/records.hpp"

#include <cstdint>
#include <memory>
#include <optional>
#include <string>
#include <string_view>
#include <type_traits>
#include <vector>

struct sqlite3;

namespace deflect::db {

/// How SQLite journals writes. WAL is fast and lets readers (query, report, pandas) run while the
/// campaign writes, but needs shared memory, which network file systems (NFS, Lustre, GPFS) do
/// not provide reliably; `rollback` (journal_mode=DELETE) is the mode for those. `automatic`
/// picks rollback when the file lies on a network file system and WAL otherwise.
enum class JournalMode { automatic, wal, rollback };

[[nodiscard]] const char* to_string(JournalMode mode);
/// "auto", "wal" or "rollback" (also "delete"); throws DbError otherwise.
[[nodiscard]] JournalMode journal_mode_from_string(std::string_view name);

struct OpenOptions {
  bool read_only = false;   ///< query/report/status open read-only; nothing is migrated then
  bool create = true;       ///< create a new deflect database when the file does not exist
  JournalMode journal = JournalMode::automatic;
  int busy_timeout_ms = 10000;  ///< how long a reader waits for a writer's lock, ms
  /// A read-write open takes the writer lock (acquire_writer_lock) so that a second campaign
  /// process on the same file is refused at once. Every mutating call requires the lock.
  bool writer_lock = true;
  double stale_lock_after_s = 300.0;  ///< see acquire_writer_lock
};

/// The holder of the writer lock, as recorded in the database.
struct WriterLockInfo {
  std::int64_t pid = 0;
  std::string host;
  std::string process_start;     ///< start time of that process (guards against pid reuse)
  double acquired_at_unix_s = 0.0;
  double heartbeat_at_unix_s = 0.0;
};

/// One state change of a run, kept as an audit trail.
struct RunEvent {
  std::int64_t run_id = 0;
  std::optional<RunState> from;  ///< empty for the creation of the run
  RunState to = RunState::planned;
  int attempt = 0;
  double at_unix_s = 0.0;
  std::string note;
};

/// Everything the campaign learns when a run ends; stored in one transaction by finish_run.
struct RunOutcome {
  RunState state = RunState::finished;  ///< finished, stopped_early or failed
  std::string reason;                   ///< required for stopped_early and failed
  std::optional<double> wall_time_s;
  std::optional<MetricsRecord> metrics; ///< run_id is filled in by the store
  std::vector<HistorySample> history;   ///< replaces the stored history; empty keeps it as it is
  /// One per quantity; run_id filled in by the store. The delta_v and beta fits' asymptotes
  /// fill the metrics' ∞ values where those are empty.
  std::vector<FitRecord> fits;
};

class Store {
 public:
  /// The schema this build writes. Version history is in docs/db.md.
  static constexpr int current_schema_version = 3;

  /// Opens (and, unless read_only, creates or migrates) the database at `path`. The path
  /// ":memory:" gives the in-memory twin (same schema and contract, gone when closed).
  [[nodiscard]] static Store open(const std::string& path, const OpenOptions& options = {});
  [[nodiscard]] static Store open_memory();

  Store(Store&&) noexcept;
  Store& operator=(Store&&) noexcept;
  Store(const Store&) = delete;
  Store& operator=(const Store&) = delete;
  ~Store();  ///< releases the writer lock if held

  [[nodiscard]] const std::string& path() const;
  [[nodiscard]] bool is_memory() const;
  [[nodiscard]] bool is_read_only() const;
  [[nodiscard]] int schema_version() const;          ///< of the open database
  [[nodiscard]] JournalMode journal_mode() const;    ///< effective (never automatic)
  [[nodiscard]] std::string deflect_version_created() const;  ///< meta: who created the file

  // --- transactions -------------------------------------------------------------------------
  /// RAII transaction: BEGIN IMMEDIATE at the outermost level, a SAVEPOINT when nested. Rolled
  /// back by the destructor unless commit() was called.
  class Transaction {
   public:
    Transaction(Transaction&&) noexcept;
    Transaction& operator=(Transaction&&) = delete;
    Transaction(const Transaction&) = delete;
    Transaction& operator=(const Transaction&) = delete;
    ~Transaction();
    void commit();

   private:
    friend class Store;
    explicit Transaction(Store& store);
    Store* store_;
    int depth_;
    bool done_ = false;
  };
  [[nodiscard]] Transaction transaction();

  /// Runs f() in one transaction; commits when it returns, rolls back when it throws.
  template <class F>
  decltype(auto) in_transaction(F&& f) {
    Transaction tx = transaction();
    if constexpr (std::is_void_v<std::invoke_result_t<F&>>) {
      f();
      tx.commit();
    } else {
      decltype(auto) value = f();
      tx.commit();
      return value;
    }
  }

  // --- the writer lock ----------------------------------------------------------------------
  /// Takes the writer lock for this process (done by open unless OpenOptions::writer_lock is
  /// false; calling it again while held does nothing). A lock held by a live process is refused with
  /// LockedError (its pid and host). A lock is stale, and taken over, when its process is gone
  /// (same host: kill(pid, 0) fails or its start time differs) or, from another host, when its
  /// heartbeat is older than stale_after_s.
  void acquire_writer_lock(double stale_after_s = 300.0);
  /// Refreshes the heartbeat; the campaign loop calls it at least every stale_after_s / 3.
  /// Throws LockedError when another process has taken the lock over meanwhile.
  void heartbeat();
  /// Throws StorageError when the database file is no longer at path() (moved, deleted, its folder
  /// renamed or its disk gone since it was opened), before anything else is written beside it. Every
  /// write transaction checks this first; the campaign loop also checks it at each pass, before it
  /// makes run folders next to the database. No-op for in-memory and read-only stores.
  void check_file_in_place() const;
  void release_writer_lock();
  [[nodiscard]] bool holds_writer_lock() const;
  [[nodiscard]] std::optional<WriterLockInfo> writer_lock() const;

  // --- campaigns, phases, scans ---------------------------------------------------------------
  /// Stores the campaign and adds one REAL column per new axis name to runs, plus a unique
  /// index over (campaign, its axes). Throws ContractError for a duplicate name or bad axes.
  std::int64_t create_campaign(const CampaignRecord& campaign);
  [[nodiscard]] CampaignRecord campaign(std::int64_t id) const;
  [[nodiscard]] std::optional<CampaignRecord> find_campaign(std::string_view name) const;
  [[nodiscard]] std::vector<CampaignRecord> campaigns() const;
  /// The one campaign of a database that holds exactly one (the usual case); NotFoundError else.
  [[nodiscard]] CampaignRecord only_campaign() const;

  std::int64_t add_phase(const PhaseRecord& phase);
  [[nodiscard]] std::vector<PhaseRecord> phases(std::int64_t campaign_id) const;

  std::int64_t add_scan(const ScanRecord& scan);
  [[nodiscard]] ScanRecord scan(std::int64_t id) const;
  [[nodiscard]] std::vector<ScanRecord> scans(std::int64_t campaign_id) const;

  // --- runs ---------------------------------------------------------------------------------
  /// Adds a planned run (record.state must be planned; attempt is stored as 0). Throws
  /// DuplicateRunError when the campaign already has a search run with these parameter values
  /// (or, for a re-run, when its scan already re-runs that run), ContractError when the parameter
  /// names differ from the campaign's axes, or when a re-run's original is not a search run of
  /// the campaign or its parameters differ from the original's.
  std::int64_t add_run(const RunRecord& run);
  /// The search run (rerun_of empty) with exactly these parameters.
  [[nodiscard]] std::optional<std::int64_t> find_run(std::int64_t campaign_id, const Parameters& parameters) const;
  /// The re-run of original_run_id planned in scan_id.
  [[nodiscard]] std::optional<std::int64_t> find_rerun(std::int64_t scan_id, std::int64_t original_run_id) const;
  [[nodiscard]] RunRecord run(std::int64_t id) const;
  [[nodiscard]] std::vector<RunRecord> runs(std::int64_t campaign_id) const;
  [[nodiscard]] std::vector<RunRecord> runs_in_state(std::int64_t campaign_id, RunState state) const;
  [[nodiscard]] std::vector<RunRecord> runs_of_scan(std::int64_t scan_id) const;

  /// planned|submitted|running|failed → submitted; attempt + 1. Resubmitting a failed run drops
  /// the metrics, history and fits of its failed attempt.
  void mark_submitted(std::int64_t run_id, const JobInfo& job, const std::string& run_dir);
  /// submitted → running (or running → running to refresh the job info, e.g. the real pid).
  void mark_running(std::int64_t run_id, const JobInfo& job);
  /// Ends the run (finished | stopped_early | failed) and stores its metrics, history and fits,
  /// all in one transaction.
  void finish_run(std::int64_t run_id, const RunOutcome& outcome);
  /// Shorthand for finish_run with state failed and nothing else known.
  void mark_failed(std::int64_t run_id, const std::string& reason);

  /// While a run is going: the monitor's latest history and fit (refused for final runs).
  void replace_history(std::int64_t run_id, const std::vector<HistorySample>& samples);
  void record_fit(const FitRecord& fit);

  [[nodiscard]] std::vector<HistorySample> history(std::int64_t run_id) const;
  [[nodiscard]] std::vector<FitRecord> fits(std::int64_t run_id) const;
  [[nodiscard]] std::optional<FitRecord> fit(std::int64_t run_id, std::string_view quantity) const;
  [[nodiscard]] std::optional<MetricsRecord> metrics(std::int64_t run_id) const;
  [[nodiscard]] std::vector<RunEvent> events(std::int64_t run_id) const;

  /// The raw connection, for read-only SQL beyond this interface (tests, ad-hoc reports).
  [[nodiscard]] sqlite3* native_handle() const;

  struct Impl;

 private:
  explicit Store(std::unique_ptr<Impl> impl);
  void check_rerun_original(const RunRecord& rerun, const std::vector<std::string>& axes) const;
  std::unique_ptr<Impl> impl_;
};

}  // namespace deflect::db
