// The database under faults while `deflect campaign run` works: the process killed inside a write
// transaction, the disk filling up, the database's folder moved away. Each time the campaign must stop
// (or die) without damage, say why where it can, and a later `campaign run` must finish it with the
// same runs as an uninterrupted campaign: none lost, none twice. The campaign is the model solver's
// (a test double of `deflect solve`) run by the local launcher, so each campaign takes about a second.
#include "campaign_test_support.hpp"

#include "deflect/campaign/campaign.hpp"
#include "deflect/campaign/cli.hpp"
#include "deflect/db/store.hpp"

#include <catch2/catch.hpp>

#include <sqlite3.h>
#include <sys/resource.h>

#include <csignal>

namespace deflect::test {
namespace {

using nlohmann::json;

/// One phase, two scans of three to four runs after a random first scan of six.
json small_campaign(double seconds_per_row) {
  auto doc = model_campaign_document(DEFLECT_MODEL_SOLVER);
  doc["model"]["seconds_per_row"] = seconds_per_row;
  auto phase = doc["campaign"]["phases"][0];
  phase["scans"] = 3;
  phase["first_scan_runs"] = 6;
  phase["batch"] = {{"min", 3}, {"max", 4}};
  doc["campaign"]["phases"] = json::array({phase});
  return doc;
}

fs::path new_campaign(const fs::path& dir, const json& doc) {
  fs::create_directories(dir);
  write_json(dir / "campaign.json", doc);
  campaign::create_campaign((dir / "campaign.json").string(), (dir / "campaign.sqlite").string());
  return dir / "campaign.sqlite";
}

std::vector<std::string> campaign_run(const fs::path& db) {
  return {DEFLECT_BINARY, "campaign", "run", "--db", db.string(), "--log", "json"};
}

std::string tail_of(const std::string& text) { return text.substr(text.size() > 3000 ? text.size() - 3000 : 0); }

/// `PRAGMA integrity_check` of the file as it is on disk (WAL included), read-only.
std::string integrity(const fs::path& db) {
  sqlite3* handle = nullptr;
  std::string answer;
  if (sqlite3_open_v2(db.c_str(), &handle, SQLITE_OPEN_READONLY, nullptr) == SQLITE_OK) {
    sqlite3_exec(
        handle, "PRAGMA integrity_check",
        [](void* out, int, char** values, char**) {
          *static_cast<std::string*>(out) += values[0] ? values[0] : "NULL";
          return 0;
        },
        &answer, nullptr);
  }
  sqlite3_close(handle);
  return answer;
}

void require_same(const CampaignDigest& a, const CampaignDigest& b) {
  REQUIRE(a.scans == b.scans);
  REQUIRE(a.runs.size() == b.runs.size());
  for (std::size_t i = 0; i < a.runs.size(); ++i) CHECK(a.runs[i] == b.runs[i]);
}

/// The campaign run to its end without faults (the digest the faulted ones must reach).
CampaignDigest reference(const fs::path& dir, const json& doc) {
  const auto db = new_campaign(dir / "reference", doc);
  const auto r = run_process(campaign_run(db), {}, dir / "reference.log");
  INFO(tail_of(r.output));
  REQUIRE(r.exit_code == 0);
  return digest(db);
}

/// `deflect ARGS...` (run_cli, what main() calls) in a forked child whose writes past `limit` bytes
/// of any file fail (EFBIG), as on a full disk; the solver jobs it starts inherit the limit. In a
/// child of this process rather than the `deflect` executable, whose MPI_Init needs files larger
/// than the limit. Output goes to `log` and is read back.
ProcessResult run_cli_with_file_size_limit(const std::vector<std::string>& args, rlim_t limit, const fs::path& log) {
  const pid_t pid = ::fork();
  if (pid == 0) {
    std::signal(SIGXFSZ, SIG_IGN);  // a write past the limit fails instead of killing the writer
    const int fd = ::open(log.c_str(), O_WRONLY | O_CREAT | O_APPEND, 0644);
    if (fd >= 0) {
      ::dup2(fd, 1);
      ::dup2(fd, 2);
    }
    const rlimit rl{limit, limit};
    if (::setrlimit(RLIMIT_FSIZE, &rl) != 0) ::_exit(126);
    std::vector<std::string> words{"deflect"};
    words.insert(words.end(), args.begin(), args.end());
    std::vector<char*> argv;
    for (auto& word : words) argv.push_back(word.data());
    argv.push_back(nullptr);
    const int code = campaign::run_cli(static_cast<int>(words.size()), argv.data());
    std::cout.flush();
    std::cerr.flush();
    ::_exit(code);
  }
  int status = 0;
  ::waitpid(pid, &status, 0);
  ProcessResult result;
  if (WIFEXITED(status)) result.exit_code = WEXITSTATUS(status);
  if (WIFSIGNALED(status)) result.signal = WTERMSIG(status);
  std::ifstream in(log);
  result.output.assign(std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>());
  return result;
}

}  // namespace

// A torn write: DEFLECT_DB_FAULT=commit:n kills the campaign process (SIGKILL) inside its n-th write
// transaction, after every statement ran and before COMMIT, so SQLite must throw the half-done
// transaction away on the next open. n grows from 1 so that the kills land in every kind of write
// (writer lock, scans, runs planned, submitted, running, results with histories and fits).
TEST_CASE("hostile input: kill -9 inside a write transaction of campaign run, again and again, loses nothing",
          "[hostile][db][resume]") {
  TempDir dir("db-torn");
  const auto doc = small_campaign(0.002);
  const auto expected = reference(dir.path(), doc);
  const auto db = new_campaign(dir / "torn", doc);
  const auto log = dir / "torn.log";
  int kills = 0, starts = 0;
  bool finished = false;
  for (long n = 1; n <= 40 && !finished; n += 1 + n / 4) {
    const auto r = run_process(campaign_run(db), {"DEFLECT_DB_FAULT=commit:" + std::to_string(n)}, log);
    ++starts;
    if (r.signal == SIGKILL) {
      ++kills;
      INFO("after the kill in write transaction " << n);
      REQUIRE(integrity(db) == "ok");
    } else {
      INFO(tail_of(r.output));
      REQUIRE(r.exit_code == 0);  // the campaign ended in fewer than n write transactions
      finished = true;
    }
  }
  const auto last = run_process(campaign_run(db), {}, log);
  INFO(tail_of(last.output));
  REQUIRE(last.exit_code == 0);
  REQUIRE(last.output.find("campaign complete") != std::string::npos);
  CHECK(integrity(db) == "ok");
  std::cout << "torn writes: " << kills << " kills inside a write transaction in " << starts << " starts\n";
  // Each start gets n - 1 transactions further before it dies, so n = 1, 2, 3, 4, 5, 7, 9, 12, 16, ...
  // kills it 8 times before the campaign (some 60 write transactions) ends in fewer than n.
  CHECK(kills >= 6);
  require_same(expected, digest(db));
}

// A disk that fills up while the campaign works (RLIMIT_FSIZE on the campaign process: the database's
// write-ahead log cannot grow past the limit, which SQLite reports as a write error). The campaign
// must stop with exit 1 and a message naming the database and the cause, and `campaign run` without
// the limit must finish it as if nothing had happened.
TEST_CASE("hostile input: the disk fills up during campaign run; it stops saying so and resumes losing nothing",
          "[hostile][db][resume]") {
  TempDir dir("db-full");
  const auto doc = small_campaign(0.002);
  const auto expected = reference(dir.path(), doc);
  const auto db = new_campaign(dir / "full", doc);
  const auto log = dir / "full.log";
  // Room for the database as created and some 20 pages of log: the first scan's writes fit, the
  // campaign's end does not.
  const auto limit = static_cast<rlim_t>(fs::file_size(db) + 80 * 1024);
  const auto r = run_cli_with_file_size_limit({"campaign", "run", "--db", db.string(), "--log", "json"}, limit, log);
  INFO(tail_of(r.output));
  REQUIRE(r.exit_code == 1);
  CHECK(r.output.find("deflect: error: " + fs::absolute(db).string() + ": ") != std::string::npos);
  CHECK(r.output.find("is the disk full, or over a quota or file size limit?") != std::string::npos);
  CHECK(r.output.find("Assertion") == std::string::npos);
  CHECK(integrity(db) == "ok");
  {
    // The campaign got somewhere before the disk was full (so the resume below has work to keep).
    auto store = db::Store::open(db.string(), {.read_only = true});
    CHECK_FALSE(store.runs(store.only_campaign().id).empty());
  }
  const auto resumed = run_process(campaign_run(db), {}, log);
  INFO(tail_of(resumed.output));
  REQUIRE(resumed.exit_code == 0);
  REQUIRE(resumed.output.find("campaign complete") != std::string::npos);
  require_same(expected, digest(db));
}

// The database's folder renamed while the campaign works (a user tidying up, an unmounted disk).
// SQLite would go on writing to the open file in its new place while run folders were made at the old
// path; instead the campaign stops at its next pass or write with exit 1, naming the database, and
// makes nothing at the old path. With the folder back, `campaign run` finishes the campaign.
TEST_CASE("hostile input: the database's folder disappears during campaign run; it stops and resumes when it is back",
          "[hostile][db][resume]") {
  TempDir dir("db-moved");
  const auto doc = small_campaign(0.01);
  const auto expected = reference(dir.path(), doc);
  const fs::path home = dir / "moved";
  const auto db = new_campaign(home, doc);
  const auto log = dir / "moved.log";
  std::vector<std::string> args = campaign_run(db);
  std::vector<char*> c_args;
  for (auto& a : args) c_args.push_back(a.data());
  c_args.push_back(nullptr);
  const pid_t pid = ::fork();
  if (pid == 0) {
    const int fd = ::open(log.c_str(), O_WRONLY | O_CREAT | O_APPEND, 0644);
    ::dup2(fd, 1);
    ::dup2(fd, 2);
    ::execv(c_args[0], c_args.data());
    ::_exit(127);
  }
  // Wait for the first finished run, then move the folder away.
  const auto started = std::chrono::steady_clock::now();
  const auto elapsed = [&] { return std::chrono::duration<double>(std::chrono::steady_clock::now() - started).count(); };
  bool some_finished = false;
  while (!some_finished && elapsed() < 30) {
    std::this_thread::sleep_for(std::chrono::milliseconds(50));
    std::ifstream in(log);
    const std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
    some_finished = text.find("\"event\":\"finished\"") != std::string::npos;
  }
  REQUIRE(some_finished);
  const fs::path away = dir / "moved-away";
  fs::rename(home, away);
  int status = 0;
  while (::waitpid(pid, &status, WNOHANG) == 0 && elapsed() < 60) std::this_thread::sleep_for(std::chrono::milliseconds(20));
  if (elapsed() >= 60) ::kill(pid, SIGKILL);
  std::ifstream in(log);
  const std::string output((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  INFO(tail_of(output));
  REQUIRE(WIFEXITED(status));
  CHECK(WEXITSTATUS(status) == 1);
  CHECK(output.find("deflect: error: " + db.string() + ": is no longer there") != std::string::npos);
  CHECK_FALSE(fs::exists(home));  // nothing was made at the old path
  // Jobs the campaign had started may still be writing in the moved folder: let them end first, as a
  // user putting the folder back would find them done.
  std::this_thread::sleep_for(std::chrono::seconds(1));
  fs::rename(away, home);
  CHECK(integrity(db) == "ok");
  const auto resumed = run_process(campaign_run(db), {}, log);
  INFO(tail_of(resumed.output));
  REQUIRE(resumed.exit_code == 0);
  REQUIRE(resumed.output.find("campaign complete") != std::string::npos);
  require_same(expected, digest(db));
}

}  // namespace deflect::test
