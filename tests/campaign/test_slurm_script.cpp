// The Slurm launcher's pure parts: settings, batch script, squeue parsing, state mapping.
// The launcher against a real Slurm is in test_slurm_cluster.cpp.
#include "deflect/campaign/launch_slurm.hpp"

#include <catch2/catch.hpp>

#include <cstdlib>
#include <iostream>

using namespace deflect::campaign;

namespace {
bool contains(const std::string& text, const std::string& part) { return text.find(part) != std::string::npos; }
}  // namespace

TEST_CASE("slurm settings are read with units and unknown keys refused", "[slurm]") {
  const auto s = slurm_settings_from_json(nlohmann::json{{"partition", "batch"},
                                                         {"account", "proj42"},
                                                         {"time_limit_s", 3600 * 30 + 1},
                                                         {"cpus_per_task", 2},
                                                         {"sbatch_options", {"--mem-per-cpu=2G", "--constraint=ib"}},
                                                         {"srun_options", {"--mpi=pmix"}},
                                                         {"setup", {"module load openmpi"}},
                                                         {"max_jobs", 8}});
  CHECK(s.partition == "batch");
  CHECK(s.account == "proj42");
  CHECK(s.time_limit_s == 3600 * 30 + 1);
  CHECK(s.cpus_per_task == 2);
  CHECK(s.max_jobs == 8);
  CHECK(s.sbatch_options.size() == 2);

  const auto message = [](const nlohmann::json& j) {
    try {
      (void)slurm_settings_from_json(j, "c.json", "/campaign/launcher/slurm");
    } catch (const deflect::solver::ConfigError& e) {
      return std::string(e.what());
    }
    return std::string("accepted");
  };
  CHECK(contains(message({{"partion", "x"}}), "c.json: /campaign/launcher/slurm/partion"));
  CHECK(contains(message({{"time_limit_s", -1}}), "/campaign/launcher/slurm/time_limit_s: expected a number in [0,"));
  CHECK(contains(message({{"sbatch_options", {"mem=2G"}}}), "starting with '-'"));
  CHECK(contains(message({{"partition", "a b"}}), "/campaign/launcher/slurm/partition"));
  CHECK(contains(message({{"cpus_per_task", 0}}), "[1, 4096]"));
}

TEST_CASE("slurm time limits round up to whole minutes", "[slurm]") {
  CHECK(slurm_time_limit(1) == "0-00:01:00");
  CHECK(slurm_time_limit(60) == "0-00:01:00");
  CHECK(slurm_time_limit(61) == "0-00:02:00");
  CHECK(slurm_time_limit(86400 + 3600 * 2 + 59 * 60) == "1-02:59:00");
  CHECK(slurm_time_limit(19 * 3600) == "0-19:00:00");
}

TEST_CASE("slurm batch script carries the job's resources and the srun line", "[slurm]") {
  SlurmSettings s;
  s.partition = "short";
  s.time_limit_s = 7200;
  s.signal_before_limit_s = 300;
  s.sbatch_options = {"--mem-per-cpu=2G"};
  s.srun_options = {"--mpi=pmix"};
  s.setup = {"module load openmpi"};
  JobRequest r;
  r.run_key = "c1-s3 r12";  // a blank becomes '_' in the job name
  r.run_dir = "/scratch/c1/run 12";
  r.ranks = 4;
  r.attempt = 2;
  CHECK_THROWS_WITH(slurm_batch_script(s, {"deflect", "solve"}, r), Catch::Contains("#SBATCH lines cannot carry"));
  r.run_dir = "/scratch/c1/run12";
  const auto script = slurm_batch_script(s, {"/opt/deflect", "solve", "/scratch/c1/run12/run.json", "--out",
                                             "/scratch/c1/run12", "--restart", "it's"}, r);
  INFO(script);
  CHECK(script.rfind("#!/bin/bash\n", 0) == 0);
  CHECK(contains(script, "#SBATCH --job-name=c1-s3_r12\n"));
  CHECK(contains(script, "#SBATCH --ntasks=4\n"));
  CHECK(contains(script, "#SBATCH --cpus-per-task=1\n"));
  CHECK(contains(script, "\nexport OMP_NUM_THREADS=1\n"));  // threads per rank = cpus per task
  CHECK(script.find("export OMP_NUM_THREADS") < script.find("\nsrun "));
  CHECK(contains(script, "#SBATCH --chdir=/scratch/c1/run12\n"));
  CHECK(contains(script, "#SBATCH --output=/scratch/c1/run12/slurm-a2-%j.log\n"));
  CHECK(contains(script, "#SBATCH --no-requeue\n"));
  CHECK(contains(script, "#SBATCH --partition=short\n"));
  CHECK(contains(script, "#SBATCH --time=0-02:00:00\n"));
  CHECK(contains(script, "#SBATCH --signal=TERM@300\n"));
  CHECK(contains(script, "#SBATCH --mem-per-cpu=2G\n"));
  CHECK(contains(script, "\nmodule load openmpi\n"));
  CHECK(contains(script, "\nsrun --ntasks=4 --cpus-per-task=1 --mpi=pmix /opt/deflect solve /scratch/c1/run12/run.json "
                         "--out /scratch/c1/run12 --restart 'it'\\''s'\n"));
  CHECK(contains(script, "slurm-a2-\"$SLURM_JOB_ID\".exit"));
  CHECK_FALSE(contains(script, "--account"));
  // The setup lines come before srun, the #SBATCH lines before any command (sbatch stops reading them there).
  CHECK(script.find("module load") > script.rfind("#SBATCH"));
}

TEST_CASE("slurm squeue lines and states are understood", "[slurm]") {
  const auto entries = parse_squeue("12|RUNNING|None|/runs/a\n13|PENDING|Resources|/runs/with|bar\ngarbage\n"
                                    "14|CANCELLED|None|/runs/c   \n");
  REQUIRE(entries.size() == 3);
  CHECK(entries.at("12").state == "RUNNING");
  CHECK(entries.at("13").reason == "Resources");
  CHECK(entries.at("13").work_dir == "/runs/with|bar");
  CHECK(entries.at("14").work_dir == "/runs/c");
  CHECK(job_state_from_slurm("PENDING") == JobState::queued);
  CHECK(job_state_from_slurm("CONFIGURING") == JobState::queued);
  CHECK(job_state_from_slurm("RUNNING") == JobState::running);
  CHECK(job_state_from_slurm("COMPLETING") == JobState::running);  // processes still exiting
  CHECK(job_state_from_slurm("SUSPENDED") == JobState::running);
  for (const char* s : {"COMPLETED", "FAILED", "CANCELLED", "TIMEOUT", "NODE_FAIL", "OUT_OF_MEMORY", "PREEMPTED"}) {
    INFO(s);
    CHECK(job_state_from_slurm(s) == JobState::ended);
  }
  CHECK(job_state_from_slurm("CANCELLED by 0") == JobState::ended);
}

TEST_CASE("slurm command runner captures output, exit code and timeouts", "[slurm]") {
  const auto ok = detail::run_command({"/bin/sh", "-c", "echo out; echo err >&2; exit 3"}, 10);
  CHECK(ok.exit_code == 3);
  CHECK(ok.out == "out\n");
  CHECK(ok.err == "err\n");
  const auto slow = detail::run_command({"/bin/sh", "-c", "sleep 5"}, 0.3);
  CHECK(slow.timed_out);
  CHECK(slow.exit_code == -1);
  const auto missing = detail::run_command({"/no/such/tool"}, 1);
  CHECK(missing.exit_code != 0);
}

TEST_CASE("slurm commands and their jobs do not inherit this process's MPI runtime", "[slurm]") {
  // MPI_Init (tests/catch_main.cpp) left the singleton's PMIx server address in our environment; a job
  // submitted with it would try to join this process's MPI job instead of starting its own.
  const bool parent_has_pmix = std::getenv("PMIX_SERVER_URI41") || std::getenv("PMIX_RANK") || std::getenv("OMPI_MCA_ess");
  std::cout << "slurm env: this process " << (parent_has_pmix ? "has" : "has no") << " MPI runtime variables\n";
  ::setenv("OMPI_ALLOW_RUN_AS_ROOT", "1", 1);
  ::setenv("DEFLECT_TEST_MARKER", "kept", 1);
  ::setenv("PMIX_SERVER_URI41", "1.0;tcp4://127.0.0.1:1", 0);  // present either way
  const auto env = detail::run_command({"/usr/bin/env"}, 10);
  REQUIRE(env.exit_code == 0);
  CHECK(contains(env.out, "DEFLECT_TEST_MARKER=kept\n"));
  CHECK(contains(env.out, "OMPI_ALLOW_RUN_AS_ROOT=1\n"));
  CHECK_FALSE(contains(env.out, "PMIX_"));
  CHECK_FALSE(contains(env.out, "OMPI_MCA_ess"));
  CHECK_FALSE(contains(env.out, "OMPI_MCA_orte_"));
  CHECK(detail::is_mpi_runtime_variable("PMIX_RANK=0"));
  CHECK_FALSE(detail::is_mpi_runtime_variable("OMPI_MCA_btl=self,vader"));  // a user's MPI setting stays
  CHECK_FALSE(detail::is_mpi_runtime_variable("SLURM_CONF=/etc/slurm/slurm.conf"));
}
