#include "deflect/campaign/cli.hpp"

#include "deflect/solver/config.hpp"
#include "deflect/solver/output.hpp"
#include "deflect/solver/parallel.hpp"
#include "deflect/solver/run.hpp"
#include "deflect/solver/simulation.hpp"
#include "deflect/solver/verify.hpp"
#include "deflect/version.hpp"

#include <CLI/CLI.hpp>
#include <hdf5.h>
#include <mpi.h>

#include <iomanip>
#include <cmath>
#include <iostream>
#include <optional>

namespace deflect::campaign {

namespace {

int rank_of_world() {
  int rank = 0;
  MPI_Comm_rank(MPI_COMM_WORLD, &rank);
  return rank;
}

void print_metrics_table(const nlohmann::json& metrics) {
  std::cout << std::left;
  for (const auto& [key, value] : metrics.items()) {
    if (value.is_object() || value.is_array()) continue;
    std::cout << "  " << std::setw(34) << key << " " << value.dump() << "\n";
  }
}

// Exit status of every refused command line, spec or config (docs/run-contract.md "Exit codes").
constexpr int usage_error_exit_code = 2;

// CLI11 answers an unknown word where a subcommand belongs with "A subcommand is required" (or
// nothing at all); name the word and the commands instead. Walks the subcommand words of argv.
std::optional<std::string> unknown_command(CLI::App& app, int argc, char** argv) {
  CLI::App* current = &app;
  std::string path = "deflect";
  for (int i = 1; i < argc; ++i) {
    const std::string word = argv[i];
    const auto subcommands = current->get_subcommands([](CLI::App*) { return true; });
    if (subcommands.empty()) return std::nullopt;
    if (!word.empty() && word[0] == '-') {
      // Where a command word belongs, CLI11 reports an unknown option as a missing subcommand.
      const auto name = word.substr(0, word.find('='));
      if (current->get_require_subcommand_min() > 0 && !current->get_option_no_throw(name))
        return "unknown option '" + name + "' for `" + path + "` (see `" + path + " --help`)";
      return std::nullopt;  // this command's options (and their values) follow
    }
    CLI::App* next = nullptr;
    std::string names;
    for (auto* sub : subcommands) {
      if (sub->get_name() == word) next = sub;
      names += (names.empty() ? "" : ", ") + sub->get_name();
    }
    if (!next) return "unknown command '" + word + "' for `" + path + "` (commands: " + names + "; see `" + path + " --help`)";
    current = next;
    path += " " + word;
  }
  return std::nullopt;
}

// main() holds SIGTERM/SIGINT until the command is known. The commands that stop gracefully take a
// held signal as their stop request (result.json "stopped" and exit 0 for `solve`, even during its
// set-up); every other command gets the default action back.
void release_held_stop_signals(int argc, char** argv) {
  std::vector<std::string> words;
  for (int i = 1; i < argc && words.size() < 2; ++i) {
    const std::string word = argv[i];
    if (word.empty() || word[0] == '-') break;
    words.push_back(word);
  }
  const bool stops_gracefully =
      (!words.empty() && words[0] == "solve") || (words.size() == 2 && words[0] == "campaign" && words[1] == "run");
  solver::release_stop_signals(stops_gracefully);
}

}  // namespace

int run_cli(int argc, char** argv) {
  // HDF5 prints its whole error stack on stderr by default; deflect reports each failure in one line.
  H5Eset_auto2(H5E_DEFAULT, nullptr, nullptr);
  CLI::App app{"deflect: inverse studies of asteroid kinetic impacts"};
  app.set_version_flag("--version", std::string("deflect ") + version_string + " (" + git_revision + ")");
  app.require_subcommand(1);

  solver::VerifyOptions verify_options;
  std::string problem;
  bool json = false;
  auto* verify = app.add_subcommand("verify", "Run an analytic verification problem and print its error norms");
  verify->add_option("problem", problem, "Problem to run")
      ->required()
      ->check(CLI::IsMember(solver::verification_problems()));
  verify->add_option("--n", verify_options.resolution, "Resolution (particles per unit length; problem-specific)")
      ->check(CLI::Range(8, 4000));
  verify->add_option("--config", verify_options.config_path, "JSON file overriding the problem's defaults")
      ->check(CLI::ExistingFile);
  verify->add_option("--out", verify_options.output_dir, "Write initial and final HDF5 snapshots (+ XDMF) here");
  verify->add_flag("--json", json, "Print the metrics as one JSON object on the last line");

  std::vector<std::string> snapshot_paths;
  double tolerance = 1e-10;
  auto* compare = app.add_subcommand("compare-snapshots",
                                     "Compare two HDF5 snapshots particle by particle (matched by id); exit 1 if they differ");
  compare->add_option("snapshots", snapshot_paths, "Two snapshot files")->required()->expected(2)->check(CLI::ExistingFile);
  compare->add_option("--tolerance", tolerance, "Largest allowed difference, relative to each field's largest magnitude");

  // deflect solve: the run contract (docs/run-contract.md); the same call as the in-process launcher's.
  solver::SolveRequest solve_request;
  auto* solve_command = app.add_subcommand("solve", "Run one simulation from a run spec into its run folder");
  solve_command->add_option("spec", solve_request.spec_path, "Run spec (JSON)")->required()->check(CLI::ExistingFile);
  solve_command
      ->add_option("--out", solve_request.out_dir,
                   "Run folder (required; created when absent; a fresh run clears only the files deflect wrote "
                   "there and refuses to start when it holds others)")
      ->required();
  solve_command->add_flag("--restart", solve_request.restart, "Continue from the newest checkpoint in the run folder");

  // Threads inside each rank (OpenMP): results are bit-identical at a fixed ranks x threads
  // layout and agree to round-off across layouts (docs/solver.md, "Threads").
  int threads = solver::max_threads();
  for (auto* command : {solve_command, verify}) {
    command->add_option("--threads", threads, "Threads per MPI rank (default: OMP_NUM_THREADS, else 1)")
        ->check(CLI::Range(1, 1024));
  }

  // `campaign new|run`, `extrapolate` (campaign/src/cli/campaign_cli.cpp): CLI11 callbacks that report
  // their errors as CLI::RuntimeError(exit code).
  void add_campaign_commands(CLI::App & app);
  add_campaign_commands(app);

  // `query`, `analyze trends`, `campaign status` (campaign/src/query/query_cli.cpp); after the above,
  // since `campaign status` joins the `campaign` subcommand.
  void add_query_commands(CLI::App & app);
  add_query_commands(app);

  // `report` (campaign/src/report/report_cli.cpp): a CLI11 callback, errors as CLI::RuntimeError(exit code).
  void register_report_command(CLI::App & app);
  register_report_command(app);

  // `show` (campaign/src/report/show_cli.cpp): a slice picture of one run's snapshot.
  void register_show_command(CLI::App & app);
  register_show_command(app);

  // `demo` (campaign/src/cli/demo.cpp): the hidden-truth inverse test, the README's first command.
  void add_demo_command(CLI::App & app);
  add_demo_command(app);

  if (const auto unknown = unknown_command(app, argc, argv)) {
    if (rank_of_world() == 0) std::cerr << "deflect: " << *unknown << "\n";
    return usage_error_exit_code;
  }
  release_held_stop_signals(argc, argv);
  try {
    app.parse(argc, argv);
  } catch (const CLI::RuntimeError& e) {
    return e.get_exit_code();  // a command's own exit status (its callback has printed why)
  } catch (const CLI::ParseError& e) {
    // --help and --version exit 0; every usage error exits 2 (CLI11's own codes, 105/106/109, are
    // not part of deflect's contract: docs/run-contract.md "Exit codes").
    const int code = rank_of_world() == 0 ? app.exit(e) : e.get_exit_code();
    return code == 0 ? 0 : usage_error_exit_code;
  }

  solver::set_threads(threads);
  const int rank = rank_of_world();
  try {
    if (*solve_command) {
      solver::install_stop_signal_handlers();
      solve_request.should_stop = [] { return solver::stop_signal_received(); };
      solve_request.progress = true;
      const auto solved = solver::solve(solve_request, MPI_COMM_WORLD);
      if (rank == 0) {
        std::cout << "deflect solve: " << solver::status_name(solved.status) << " (" << solved.reason << "), "
                  << solved.run_dir << "/result.json\n";
        print_metrics_table(solved.result["metrics"]);
      }
      return solved.exit_code();
    }
    if (*compare) {
      if (rank != 0) return 0;
      const auto a = solver::output::read_snapshot(snapshot_paths[0]);
      const auto b = solver::output::read_snapshot(snapshot_paths[1]);
      if (a.ids != b.ids) {
        std::cout << "particle ids differ (" << a.ids.size() << " vs " << b.ids.size() << " particles)\n";
        return 1;
      }
      bool same = true;
      std::cout << "t = " << a.time << " s vs " << b.time << " s, " << a.ids.size() << " particles\n";
      for (std::size_t f = 0; f < a.field_names.size(); ++f) {
        const auto& x = a.values[f];
        const auto& y = b.field(a.field_names[f]);
        double scale = 0.0, worst = 0.0;
        for (std::size_t k = 0; k < x.size(); ++k) scale = std::max(scale, std::abs(x[k]));
        for (std::size_t k = 0; k < x.size(); ++k) worst = std::max(worst, std::abs(x[k] - y[k]));
        const double relative = scale > 0 ? worst / scale : worst;
        same = same && relative <= tolerance;
        std::cout << "  " << std::setw(28) << a.field_names[f] << " max |diff| / max |value| = " << relative << "\n";
      }
      std::cout << (same ? "snapshots agree" : "snapshots DIFFER") << " within " << tolerance << "\n";
      return same ? 0 : 1;
    }
    if (*verify) {
      verify_options.progress = !json;
      const auto metrics = solver::run_verification(problem, verify_options, MPI_COMM_WORLD);
      if (rank == 0) {
        if (!json) {
          std::cout << "deflect verify " << problem << "\n";
          print_metrics_table(metrics);
        } else {
          std::cout << metrics.dump() << std::endl;
        }
      }
      return 0;
    }
  } catch (const solver::ConfigError& e) {
    if (rank == 0) std::cerr << "deflect: config error: " << e.what() << "\n";
    return 2;
  } catch (const solver::SimulationError& e) {
    std::cerr << "deflect: simulation failed: " << e.what() << "\n";
    return 3;
  } catch (const std::exception& e) {
    std::cerr << "deflect: error: " << e.what() << "\n";
    return 1;
  }
  return 0;
}

}  // namespace deflect::campaign
