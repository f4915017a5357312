// Databases under faults a user meets: a folder or file they may not write, a disk that fills up.
#include "hostile_input_support.hpp"

#include "deflect/campaign/campaign.hpp"

#include <catch2/catch.hpp>

#include <sys/resource.h>

#include <csignal>
#include <cstdio>

namespace deflect::test {
namespace {

/// A database made by `campaign new` from the demo_tiny campaign.
fs::path make_database(const fs::path& dir) {
  write_json(dir / "c.json", hostile::demo_tiny_campaign());
  campaign::create_campaign((dir / "c.json").string(), (dir / "c.sqlite").string());
  return dir / "c.sqlite";
}

/// Runs `body` in a child process and returns its exit status (99: killed by a signal).
int in_child(const std::function<int()>& body) {
  const pid_t child = ::fork();
  if (child == 0) ::_exit(body());
  int status = 0;
  ::waitpid(child, &status, 0);
  return WIFEXITED(status) ? WEXITSTATUS(status) : 99;
}

}  // namespace

// docs/query.md promises that query and status open the database read-only; a WAL database in a folder
// the reader may not write needs SQLite's immutable mode (plain mode=ro fails: "attempt to write a
// readonly database"). As root every file is writable, so the reader runs as nobody in a child.
TEST_CASE("hostile input: query and status read a database whose file and folder they may not write", "[hostile][db]") {
  TempDir root("readonly");
  const fs::path dir = root / "locked";
  fs::create_directories(dir);
  const fs::path db = make_database(dir);
  fs::remove(dir / "c.json");
  REQUIRE_FALSE(fs::exists(dir / "c.sqlite-wal"));
  fs::permissions(db, fs::perms::owner_read | fs::perms::group_read | fs::perms::others_read);
  fs::permissions(dir, fs::perms::owner_read | fs::perms::owner_exec | fs::perms::group_read | fs::perms::group_exec |
                           fs::perms::others_read | fs::perms::others_exec);
  const auto before = hostile::fingerprint(dir);
  // Exit status of the reader: 0 read the campaign, 10 + n for other failures (stderr says which).
  const auto read_as_other_user = [&]() -> int {
    const pid_t child = ::fork();
    REQUIRE(child >= 0);
    if (child == 0) {
      if (::geteuid() == 0 && (::setgid(65534) != 0 || ::setuid(65534) != 0)) ::_exit(11);
      try {
        const auto store = db::Store::open(db.string(), {.read_only = true});
        ::_exit(store.campaigns().size() == 1 && store.campaigns().front().name == "hostile" ? 0 : 12);
      } catch (const std::exception& e) {
        std::fprintf(stderr, "reader: %s\n", e.what());
        ::_exit(13);
      }
    }
    int status = 0;
    ::waitpid(child, &status, 0);
    return WIFEXITED(status) ? WEXITSTATUS(status) : 99;
  };
  CHECK(read_as_other_user() == 0);
  CHECK(hostile::fingerprint(dir) == before);
  fs::permissions(dir, fs::perms::owner_all);
}

// A full disk, made by RLIMIT_FSIZE in a child (no privileges needed; writes past 16 KiB fail with
// EFBIG, which SQLite reports like a full disk). Before, the failed migration's ROLLBACK ("cannot
// rollback - no transaction is active") replaced the reason, and an empty database file stayed.
TEST_CASE("hostile input: campaign new on a full disk says so and leaves no file", "[hostile][db]") {
  TempDir root("full-disk");
  write_json(root / "c.json", hostile::demo_tiny_campaign());
  const fs::path db = root / "c.sqlite";
  const auto before = hostile::fingerprint(root.path());
  const int status = in_child([&] {
    std::signal(SIGXFSZ, SIG_IGN);
    const rlimit limit{16 * 1024, 16 * 1024};
    if (::setrlimit(RLIMIT_FSIZE, &limit) != 0) return 11;
    try {
      campaign::create_campaign((root / "c.json").string(), db.string());
      return 12;  // the limit did not bite: the test proves nothing
    } catch (const std::exception& e) {
      const std::string message = e.what();
      std::fprintf(stderr, "refused: %s\n", message.c_str());
      const bool names_file = message.find(db.string()) != std::string::npos;
      const bool says_why = message.find("disk is full") != std::string::npos ||
                            message.find("disk I/O error") != std::string::npos;
      const bool masked = message.find("cannot rollback") != std::string::npos;
      return names_file && says_why && !masked ? 0 : 13;
    }
  });
  CHECK(status == 0);
  CHECK_FALSE(fs::exists(db));
  CHECK(hostile::fingerprint(root.path()) == before);
}

}  // namespace deflect::test
