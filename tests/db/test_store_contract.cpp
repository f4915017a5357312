// The storage contract (docs/db.md), run over the file database and its in-memory twin alike.
#include "db_test_support.hpp"

#include <catch2/catch.hpp>
#include <sqlite3.h>

#include <cmath>
#include <limits>

using namespace deflect::db;
using deflect::db::test::make_small_campaign;
using deflect::db::test::open_backend;
using deflect::db::test::planned_run;
using deflect::db::test::ScratchDir;

namespace {

JobInfo local_job(std::int64_t pid) {
  JobInfo job;
  job.launcher = "local";
  job.host = "node1";
  job.pid = pid;
  job.process_start = "12345";
  return job;
}

std::int64_t count_rows(Store& store, const std::string& sql) {
  sqlite3_stmt* stmt = nullptr;
  REQUIRE(sqlite3_prepare_v2(store.native_handle(), sql.c_str(), -1, &stmt, nullptr) == SQLITE_OK);
  REQUIRE(sqlite3_step(stmt) == SQLITE_ROW);
  const auto n = sqlite3_column_int64(stmt, 0);
  sqlite3_finalize(stmt);
  return n;
}

}  // namespace

TEST_CASE("store contract: campaign, phases and scans round trip", "[db][contract]") {
  const std::string backend = GENERATE(as<std::string>{}, "memory", "file");
  INFO("backend " << backend);
  ScratchDir dir;
  Store store = open_backend(backend, dir);
  CHECK(store.schema_version() == Store::current_schema_version);
  const auto c = make_small_campaign(store);
  const auto campaign = store.only_campaign();
  CHECK(campaign.id == c.campaign_id);
  CHECK(campaign.seed == 0xfedcba9876543210ULL);
  CHECK(campaign.axis_names == std::vector<std::string>{"Y_s0_Pa", "porosity"});
  CHECK(campaign.target_delta_v_m_s.value() == -0.01972);
  CHECK(campaign.config.at("campaign").at("name") == "demo");
  CHECK(store.find_campaign("demo").has_value());
  CHECK_FALSE(store.find_campaign("other").has_value());
  CHECK_THROWS_AS(make_small_campaign(store, "demo"), ContractError);  // names are unique
  REQUIRE(store.phases(c.campaign_id).size() == 1);
  CHECK(store.phases(c.campaign_id)[0].planned_runs == 10);
  REQUIRE(store.scans(c.campaign_id).size() == 1);
  CHECK(store.scan(c.scan_id).kind == "random");
  CHECK(store.scan(c.scan_id).surrogate.is_null());
  CHECK_THROWS_AS(store.campaign(999), NotFoundError);

  CampaignRecord bad;
  bad.name = "bad";
  bad.axis_names = {"state"};  // a fixed column of runs
  CHECK_THROWS_AS(store.create_campaign(bad), ContractError);
  bad.axis_names = {"Y s0"};  // not an identifier
  CHECK_THROWS_AS(store.create_campaign(bad), ContractError);
}

TEST_CASE("store contract: run states, attempts and the audit trail", "[db][contract]") {
  const std::string backend = GENERATE(as<std::string>{}, "memory", "file");
  INFO("backend " << backend);
  ScratchDir dir;
  Store store = open_backend(backend, dir);
  const auto c = make_small_campaign(store);
  const auto id = store.add_run(planned_run(c, 1e7, 0.2));
  CHECK(store.run(id).state == RunState::planned);
  CHECK(store.run(id).attempt == 0);
  CHECK(store.run(id).parameters.at("Y_s0_Pa") == 1e7);

  // planned -> running skips a state.
  CHECK_THROWS_AS(store.mark_running(id, local_job(10)), ContractError);
  store.mark_submitted(id, local_job(10), "runs/0001");
  CHECK(store.run(id).attempt == 1);
  CHECK(store.run(id).run_dir == "runs/0001");
  store.mark_running(id, local_job(11));
  CHECK(store.run(id).job.pid == 11);
  CHECK(store.run(id).started_at_unix_s.has_value());
  store.mark_failed(id, "node crashed");
  CHECK(store.run(id).state == RunState::failed);
  CHECK(store.run(id).reason == "node crashed");
  // A retry is one more attempt; the reason of the failed attempt is cleared.
  store.mark_submitted(id, local_job(12), "runs/0001");
  CHECK(store.run(id).attempt == 2);
  CHECK(store.run(id).reason.empty());
  store.mark_running(id, local_job(12));
  // A lost job (still "running" in the DB) is resubmitted too.
  store.mark_submitted(id, local_job(13), "runs/0001");
  CHECK(store.run(id).attempt == 3);
  store.mark_running(id, local_job(13));
  RunOutcome done;
  done.state = RunState::finished;
  done.wall_time_s = 12.5;
  store.finish_run(id, done);
  CHECK(store.run(id).state == RunState::finished);
  CHECK(store.run(id).wall_time_s.value() == 12.5);

  const auto events = store.events(id);
  // planned, submitted, running, failed, submitted, running, submitted, running, finished
  REQUIRE(events.size() == 9);
  CHECK_FALSE(events.front().from.has_value());
  CHECK(events.back().to == RunState::finished);
  CHECK(events.back().attempt == 3);

  // Reasons are required for the unhappy ends, and only end states end a run.
  const auto other = store.add_run(planned_run(c, 2e7, 0.2));
  store.mark_submitted(other, local_job(20), "runs/0002");
  RunOutcome no_reason;
  no_reason.state = RunState::stopped_early;
  CHECK_THROWS_AS(store.finish_run(other, no_reason), ContractError);
  RunOutcome not_an_end;
  not_an_end.state = RunState::running;
  CHECK_THROWS_AS(store.finish_run(other, not_an_end), ContractError);
  no_reason.reason = "dV_inf interval outside the target window";
  store.finish_run(other, no_reason);
  CHECK(store.runs_in_state(c.campaign_id, RunState::stopped_early).size() == 1);
  CHECK(store.runs_of_scan(c.scan_id).size() == 2);
}

TEST_CASE("store contract: a parameter set is unique within a campaign", "[db][contract]") {
  const std::string backend = GENERATE(as<std::string>{}, "memory", "file");
  INFO("backend " << backend);
  ScratchDir dir;
  Store store = open_backend(backend, dir);
  const auto c = make_small_campaign(store);
  const auto first = store.add_run(planned_run(c, 1e7, 0.2));
  try {
    (void)store.add_run(planned_run(c, 1e7, 0.2));
    FAIL("a duplicate parameter set was accepted");
  } catch (const DuplicateRunError& e) {
    CHECK(e.existing_run_id == first);
  }
  CHECK(store.find_run(c.campaign_id, {{"Y_s0_Pa", 1e7}, {"porosity", 0.2}}).value() == first);
  CHECK_FALSE(store.find_run(c.campaign_id, {{"Y_s0_Pa", 1e7}, {"porosity", 0.21}}).has_value());
  // The database itself refuses it too (the unique index), not only the store's check.
  const std::string raw = "INSERT INTO runs (campaign_id, scan_id, state, \"Y_s0_Pa\", porosity) VALUES (" +
                          std::to_string(c.campaign_id) + ", " + std::to_string(c.scan_id) + ", 'planned', 1e7, 0.2)";
  CHECK((sqlite3_exec(store.native_handle(), raw.c_str(), nullptr, nullptr, nullptr) & 0xff) == SQLITE_CONSTRAINT);
  // The same values in another campaign are a different run.
  const auto c2 = make_small_campaign(store, "second");
  CHECK_NOTHROW(store.add_run(planned_run(c2, 1e7, 0.2)));
  // Wrong parameter names are refused.
  auto wrong = planned_run(c, 3e7, 0.3);
  wrong.parameters = {{"Y_s0_Pa", 3e7}, {"G_s0_Pa", 1e10}};
  CHECK_THROWS_AS(store.add_run(wrong), ContractError);
  wrong.parameters = {{"Y_s0_Pa", 3e7}, {"porosity", std::nan("")}};
  CHECK_THROWS_AS(store.add_run(wrong), ContractError);
}

TEST_CASE("store contract: outputs round trip and finished runs are immutable", "[db][contract]") {
  const std::string backend = GENERATE(as<std::string>{}, "memory", "file");
  INFO("backend " << backend);
  ScratchDir dir;
  Store store = open_backend(backend, dir);
  const auto c = make_small_campaign(store);
  const auto id = store.add_run(planned_run(c, 1e7, 0.2));
  store.mark_submitted(id, local_job(1), "runs/0001");
  store.mark_running(id, local_job(1));

  // The monitor's history and fit while the run goes.
  std::vector<HistorySample> partial(3);
  for (std::size_t k = 0; k < partial.size(); ++k) partial[k].time_s = 0.01 * static_cast<double>(k);
  store.replace_history(id, partial);
  CHECK(store.history(id).size() == 3);

  RunOutcome outcome;
  outcome.state = RunState::finished;
  // What campaign::metrics_from_result_json makes of a result.json (tests/campaign/test_translate.cpp).
  MetricsRecord metrics;
  metrics.status = "finished";
  metrics.delta_v_m_s = -0.0195;
  metrics.beta = 2.9;
  metrics.asteroid_mass_kg = 5.9e8;
  metrics.initial_asteroid_mass_kg = 6.0e8;
  metrics.ejecta_mass_kg = 1.2e5;
  metrics.damaged_mass_fraction = 0.12;
  metrics.crater_width_x_m = 10.5;
  metrics.crater_width_y_m = 9.5;
  metrics.simulated_time_s = 0.5;
  metrics.particles = 20000;
  metrics.ranks = 2;
  metrics.steps = 900;
  metrics.result = {{"status", "finished"}, {"wall_time_s", 33.0}, {"particles", 20000}, {"deflect_version", "0.1.0"}};
  outcome.metrics = metrics;
  outcome.metrics->at_times = {{0.1, -0.018, 2.7, 5.95e8}, {0.5, -0.0195, 2.9, 5.9e8}};
  for (int k = 0; k < 50; ++k) {
    HistorySample h;
    h.time_s = 0.01 * k;
    h.delta_v_m_s = -0.0197 * (1.0 - std::exp(-h.time_s / 0.1));
    h.step = k;
    outcome.history.push_back(h);
  }
  FitRecord dv;
  dv.quantity = "delta_v";
  dv.model = "exponential";
  dv.coefficients = {-0.0197, 10.0, 0.0};
  dv.covariance = {{1e-8, 0, 0}, {0, 1e-2, 0}, {0, 0, std::numeric_limits<double>::infinity()}};
  dv.asymptote = -0.0197;
  dv.asymptote_stderr = 1e-4;
  dv.trustworthy = true;
  dv.point_count = 50;
  dv.t_max_s = 0.49;
  FitRecord beta = dv;
  beta.quantity = "beta";
  beta.asymptote = 2.95;
  beta.trustworthy = false;
  beta.problems = {"history too short"};
  outcome.fits = {dv, beta};
  store.finish_run(id, outcome);

  const auto m = store.metrics(id).value();
  CHECK(m.status == "finished");
  CHECK(m.delta_v_m_s.value() == -0.0195);
  CHECK_FALSE(m.crater_depth_m.has_value());  // null stays null
  CHECK(m.particles.value() == 20000);
  CHECK(m.delta_v_inf_m_s.value() == -0.0197);  // taken from the delta_v fit
  CHECK(m.beta_inf.value() == 2.95);
  CHECK(m.at_times.size() == 2);
  CHECK(m.result.at("deflect_version") == "0.1.0");
  CHECK(store.history(id).size() == 50);  // the final history replaced the monitor's
  const auto f = store.fit(id, "delta_v").value();
  CHECK(f.coefficients == dv.coefficients);
  CHECK(std::isinf(f.covariance[2][2]));
  CHECK(store.fit(id, "beta")->problems == std::vector<std::string>{"history too short"});
  CHECK(store.fits(id).size() == 2);

  // Immutable through the store ...
  CHECK_THROWS_AS(store.mark_submitted(id, local_job(2), "x"), ContractError);
  CHECK_THROWS_AS(store.mark_failed(id, "late failure"), ContractError);
  CHECK_THROWS_AS(store.replace_history(id, partial), ContractError);
  dv.run_id = id;
  CHECK_THROWS_AS(store.record_fit(dv), ContractError);
  // ... and through hand-written SQL (the triggers).
  for (const std::string& sql : {"UPDATE runs SET state = 'planned' WHERE id = " + std::to_string(id),
                                "DELETE FROM runs WHERE id = " + std::to_string(id),
                                "DELETE FROM history WHERE run_id = " + std::to_string(id),
                                "UPDATE metrics SET beta = 0 WHERE run_id = " + std::to_string(id),
                                "DELETE FROM fits WHERE run_id = " + std::to_string(id)}) {
    INFO(sql);
    CHECK((sqlite3_exec(store.native_handle(), sql.c_str(), nullptr, nullptr, nullptr) & 0xff) == SQLITE_CONSTRAINT);
  }
  CHECK(store.history(id).size() == 50);
  CHECK(store.run(id).state == RunState::finished);

  // A failed run's outputs go when it is retried: they belonged to the failed attempt.
  const auto failing = store.add_run(planned_run(c, 2e7, 0.3));
  store.mark_submitted(failing, local_job(3), "runs/0002");
  RunOutcome failure;
  failure.state = RunState::failed;
  failure.reason = "time step collapsed";
  failure.history = partial;
  failure.metrics = MetricsRecord{};
  store.finish_run(failing, failure);
  CHECK(store.metrics(failing).has_value());
  store.mark_submitted(failing, local_job(4), "runs/0002");
  CHECK_FALSE(store.metrics(failing).has_value());
  CHECK(store.history(failing).empty());
}

TEST_CASE("store contract: transactions are all or nothing", "[db][contract]") {
  const std::string backend = GENERATE(as<std::string>{}, "memory", "file");
  INFO("backend " << backend);
  ScratchDir dir;
  Store store = open_backend(backend, dir);
  const auto c = make_small_campaign(store);
  // A scan and its runs planned together: an error half way leaves neither.
  CHECK_THROWS_AS(store.in_transaction([&] {
                    (void)store.add_run(planned_run(c, 1e6, 0.1));
                    (void)store.add_run(planned_run(c, 2e6, 0.1));
                    (void)store.add_run(planned_run(c, 1e6, 0.1));  // duplicate: throws
                  }),
                  DuplicateRunError);
  CHECK(store.runs(c.campaign_id).empty());
  CHECK(count_rows(store, "SELECT count(*) FROM run_events") == 0);

  // Nested: an inner failure caught by the caller rolls back only the inner part.
  store.in_transaction([&] {
    (void)store.add_run(planned_run(c, 1e6, 0.1));
    try {
      store.in_transaction([&] {
        (void)store.add_run(planned_run(c, 3e6, 0.1));
        throw std::runtime_error("planning failed");
      });
    } catch (const std::runtime_error&) {
    }
    (void)store.add_run(planned_run(c, 4e6, 0.1));
  });
  const auto runs = store.runs(c.campaign_id);
  REQUIRE(runs.size() == 2);
  CHECK(runs[0].parameters.at("Y_s0_Pa") == 1e6);
  CHECK(runs[1].parameters.at("Y_s0_Pa") == 4e6);

  // Explicit Transaction objects: without commit() nothing stays.
  {
    auto tx = store.transaction();
    (void)store.add_run(planned_run(c, 5e6, 0.1));
  }
  CHECK(store.runs(c.campaign_id).size() == 2);
  {
    auto tx = store.transaction();
    (void)store.add_run(planned_run(c, 5e6, 0.1));
    tx.commit();
  }
  CHECK(store.runs(c.campaign_id).size() == 3);
}

TEST_CASE("store contract: the writer lock names its holder", "[db][contract]") {
  const std::string backend = GENERATE(as<std::string>{}, "memory", "file");
  INFO("backend " << backend);
  ScratchDir dir;
  Store store = open_backend(backend, dir);
  REQUIRE(store.holds_writer_lock());
  const auto lock = store.writer_lock().value();
  CHECK(lock.pid == static_cast<std::int64_t>(getpid()));
  CHECK_FALSE(lock.host.empty());
  const double before = lock.heartbeat_at_unix_s;
  store.heartbeat();
  CHECK(store.writer_lock()->heartbeat_at_unix_s >= before);

  // Another host's fresh lock is respected; an old heartbeat from another host is stale.
  const auto set_lock = [&](const std::string& host, double age_s) {
    const std::string sql = "UPDATE writer_lock SET pid = 4242, host = '" + host +
                            "', heartbeat_at_unix_s = heartbeat_at_unix_s - " + std::to_string(age_s);
    REQUIRE(sqlite3_exec(store.native_handle(), sql.c_str(), nullptr, nullptr, nullptr) == SQLITE_OK);
  };
  set_lock("elsewhere", 10.0);
  CHECK_THROWS_AS(store.heartbeat(), LockedError);  // the lock was taken over: stop writing
  CHECK_FALSE(store.holds_writer_lock());
  CHECK_THROWS_AS(make_small_campaign(store), ContractError);  // no lock, no writes
  try {
    store.acquire_writer_lock(300.0);
    FAIL("a live lock of another host was taken");
  } catch (const LockedError& e) {
    INFO(e.what());
    CHECK(e.pid == 4242);
    CHECK(e.host == "elsewhere");
    CHECK(std::string(e.what()).find("pid 4242 on host elsewhere") != std::string::npos);
  }
  set_lock("elsewhere", 1000.0);
  store.acquire_writer_lock(300.0);  // heartbeat 1010 s old > 300 s: stale, taken over
  CHECK(store.holds_writer_lock());
  CHECK(store.writer_lock()->pid == static_cast<std::int64_t>(getpid()));
  store.release_writer_lock();
  CHECK_FALSE(store.writer_lock().has_value());
}
