#include "deflect/campaign/cli.hpp"

#include "deflect/solver/config.hpp"
#include "deflect/solver/simulation.hpp"
#include "deflect/solver/verify.hpp"
#include "deflect/version.hpp"

#include <CLI/CLI.hpp>
#include <mpi.h>

#include <iomanip>
#include <iostream>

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

}  // namespace

int run_cli(int argc, char** argv) {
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

  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    return rank_of_world() == 0 ? app.exit(e) : (e.get_exit_code() == 0 ? 0 : 2);
  }

  const int rank = rank_of_world();
  try {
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
