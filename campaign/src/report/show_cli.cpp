// `deflect show RUN_DIR`: one slice picture of one run, from its snapshots, into an SVG file.
#include "deflect/campaign/slice.hpp"
#include "cli/cli_support.hpp"

#include <CLI/CLI.hpp>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <memory>
#include <optional>
#include <unistd.h>

namespace deflect::campaign {

namespace {

namespace fs = std::filesystem;

struct ShowArgs {
  std::string run_dir, field = "damage", out = "slice.svg";
  std::optional<double> time;
  int max_marks = 1200;
  bool list = false;
};

void show(const ShowArgs& args) {
  const auto snapshots = list_snapshots(args.run_dir);
  if (snapshots.empty())
    throw std::invalid_argument(args.run_dir + ": no snapshots (snapshots/snap_*.h5 with their .xdmf); a run writes them "
                                "with controls/snapshot_interval_s > 0, a campaign with campaign/snapshots");
  if (args.list) {
    for (const auto& s : snapshots) std::cout << s.time_s << " s  " << s.h5_path << "\n";
    return;
  }
  // The snapshot nearest the asked time (default: the last one).
  std::size_t chosen = snapshots.size() - 1;
  if (args.time) {
    for (std::size_t k = 0; k < snapshots.size(); ++k)
      if (std::abs(snapshots[k].time_s - *args.time) < std::abs(snapshots[chosen].time_s - *args.time)) chosen = k;
  }
  const SlicePlane plane = slice_plane(args.run_dir);
  const auto first = solver::output::read_snapshot(snapshots.front().h5_path);
  const SliceFrame frame = slice_frame(first, plane);
  const auto snapshot = chosen == 0 ? first : solver::output::read_snapshot(snapshots[chosen].h5_path);
  SliceOptions options;
  options.field = args.field;
  options.max_marks = args.max_marks;
  options.title = fs::path(args.run_dir).lexically_normal().filename().string();
  if (options.title.empty()) options.title = fs::path(args.run_dir).lexically_normal().parent_path().filename().string();
  const auto picture = render_slice(snapshot, plane, frame, options);

  const std::string tmp = args.out + ".tmp" + std::to_string(::getpid());
  {
    std::ofstream file(tmp, std::ios::binary);
    file << picture.svg;
    if (!file.flush()) throw std::runtime_error("cannot write " + tmp);
  }
  fs::rename(tmp, args.out);
  std::cout << "deflect show: " << args.out << " (" << picture.label << " at t = " << snapshot.time << " s from "
            << snapshots[chosen].h5_path << "; " << picture.slab_particles << " particles in the slice, "
            << picture.outside << " outside the frame, " << picture.marks << (picture.binned ? " cells" : " squares")
            << ", " << picture.svg.size() / 1024 << " KiB)\n";
  // Snapshot times are step ends a little past each interval; only a real mismatch is worth a word.
  if (args.time && std::abs(snapshot.time - *args.time) > 0.01 * std::abs(*args.time))
    std::cout << "  (no snapshot at t = " << *args.time << " s; nearest shown; `--list` lists them)\n";
}

}  // namespace

void register_show_command(CLI::App& app) {
  auto args = std::make_shared<ShowArgs>();
  auto* command = app.add_subcommand("show", "Draw a slice of a run through the impact point along the impactor's path (SVG)");
  command->add_option("run_dir", args->run_dir, "Run folder (with snapshots/)")->required()->check(CLI::ExistingDirectory);
  std::string fields;
  for (const auto& name : named_slice_fields()) fields += (fields.empty() ? "" : ", ") + name;
  command->add_option("--field", args->field, fields + ", or any scalar dataset of the snapshot (e.g. density, pressure)")
      ->capture_default_str();
  command->add_option("--time", args->time, "Simulated time [s]: the snapshot nearest to it (default: the last)");
  command->add_option("-o,--out", args->out, "SVG file to write")->capture_default_str();
  command->add_option("--max-marks", args->max_marks, "Most squares drawn; more particles are averaged onto cells")
      ->check(CLI::Range(10, 1'000'000))
      ->capture_default_str();
  command->add_flag("--list", args->list, "List the run's snapshots (time, file) and draw nothing");
  command->callback([args] { cli_support::reporting_errors([&] { show(*args); }); });
}

}  // namespace deflect::campaign
