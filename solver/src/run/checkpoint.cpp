// Checkpoints as global arrays: written with the snapshot writer (parallel HDF5, temporary name +
// rename), read back by hyperslabs so any rank count can continue a run.
#include "deflect/solver/checkpoint.hpp"

#include "deflect/solver/output.hpp"
#include "deflect/version.hpp"
#include "output/hdf5_support.hpp"
#include "run/field_columns.hpp"

#include <algorithm>
#include <array>
#include <cstdio>
#include <filesystem>
#include <stdexcept>
#include <type_traits>

namespace deflect::solver {

namespace {

namespace fs = std::filesystem;
using output::detail::check;
using output::detail::Handle;

using run::component;
using run::components_of;
using run::is_integer_field;
using run::set_component;
using run::stored_whole;

template <class F>
constexpr bool is_restart_field() {
  return run::selected<F>(role::restart);
}

std::string step_tag(long step) {
  char buffer[32];
  std::snprintf(buffer, sizeof buffer, "%010ld", step);
  return buffer;
}

// Steps of the complete checkpoints in dir, ascending.
std::vector<std::pair<long, fs::path>> list_checkpoints(const fs::path& dir) {
  std::vector<std::pair<long, fs::path>> found;
  std::error_code error;
  if (!fs::is_directory(dir, error)) return found;
  for (const auto& entry : fs::directory_iterator(dir, error)) {
    const std::string name = entry.path().filename().string();
    if (name.size() != 5 + 10 + 3 || name.rfind("ckpt_", 0) != 0 || name.substr(15) != ".h5") continue;
    const std::string digits = name.substr(5, 10);
    if (!std::all_of(digits.begin(), digits.end(), [](char c) { return c >= '0' && c <= '9'; })) continue;
    found.emplace_back(std::stol(digits), entry.path());
  }
  std::sort(found.begin(), found.end());
  return found;
}

void prune(const fs::path& dir, int keep) {
  auto found = list_checkpoints(dir);
  std::error_code ignored;
  const std::size_t keep_count = static_cast<std::size_t>(std::max(keep, 1));
  for (std::size_t k = 0; k + keep_count < found.size(); ++k) {
    fs::remove(found[k].second, ignored);
    fs::remove(output::xdmf_path_for(found[k].second.string()), ignored);
  }
  // A temporary left by a killed writer is never a checkpoint.
  for (const auto& entry : fs::directory_iterator(dir, ignored)) {
    const std::string name = entry.path().filename().string();
    if (name.rfind("ckpt_", 0) == 0 && name.find(".writing") != std::string::npos) fs::remove(entry.path(), ignored);
  }
}

// Rows [first, first + count) of /particles/<name>, `components` wide, as `memory_type`.
void read_rows(hid_t group, const std::string& name, std::int64_t first, std::int64_t count, int components,
               hid_t memory_type, void* out, const std::string& file) {
  const std::string what = "reading checkpoint dataset /particles/" + name;
  if (H5Lexists(group, name.c_str(), H5P_DEFAULT) <= 0)
    throw std::runtime_error(file + ": checkpoint has no field '" + name + "' (written by another deflect build?)");
  Handle dataset = output::detail::checked_dataset(H5Dopen2(group, name.c_str(), H5P_DEFAULT), file, what);
  Handle space = output::detail::checked_space(H5Dget_space(dataset.get()), file, what);
  const int rank = H5Sget_simple_extent_ndims(space.get());
  hsize_t dims[2] = {0, 1};
  check(H5Sget_simple_extent_dims(space.get(), dims, nullptr), file, what);
  if ((rank == 1 ? 1 : static_cast<int>(dims[1])) != components)
    throw std::runtime_error(file + ": checkpoint field '" + name + "' has " + std::to_string(dims[1]) +
                             " components, this build expects " + std::to_string(components));
  if (count == 0) return;
  const hsize_t start[2] = {static_cast<hsize_t>(first), 0};
  const hsize_t extent[2] = {static_cast<hsize_t>(count), static_cast<hsize_t>(components)};
  check(H5Sselect_hyperslab(space.get(), H5S_SELECT_SET, start, nullptr, extent, nullptr), file, what);
  Handle memory = output::detail::checked_space(H5Screate_simple(rank, extent, nullptr), file, what);
  check(H5Dread(dataset.get(), memory_type, memory.get(), space.get(), H5P_DEFAULT, out), file, what);
}

}  // namespace

std::string checkpoint_path(const std::string& dir, long step) {
  return (fs::path(dir) / ("ckpt_" + step_tag(step) + ".h5")).string();
}

std::string write_checkpoint(const std::string& dir, const Simulation& simulation, const CheckpointContent& content,
                             int keep) {
  const MPI_Comm comm = simulation.domain().comm();
  const ParticleStore& store = simulation.particles();
  const std::size_t n = store.n_owned();
  if (simulation.domain().rank() == 0) fs::create_directories(dir);
  MPI_Barrier(comm);

  const run::FlatFields flat = run::flatten_fields(store, role::restart);
  const auto fields = flat.views();
  const auto int_fields = flat.int_views();

  const ClockState& clock = content.clock;
  nlohmann::json config = {{"checkpoint",
                            {{"clock",
                              {{"time_s", clock.time},
                               {"dt_s", clock.dt},
                               {"largest_dt_s", clock.largest_dt},
                               {"initial_energy_J", clock.initial_energy},
                               {"step", clock.step}}},
                             {"loop", content.loop},
                             {"spec", content.spec}}}};
  const output::RunMetadata metadata{config, version_string, git_revision, "checkpoint"};
  const std::string path = checkpoint_path(dir, clock.step);
  output::write_snapshot(path, comm, clock.time, clock.step,
                         std::span<const std::int64_t>(store.get<field::GlobalId>().data(), n), fields, int_fields,
                         metadata);
  if (simulation.domain().rank() == 0) prune(dir, keep);
  MPI_Barrier(comm);
  return path;
}

std::optional<std::string> newest_checkpoint(const std::string& dir, MPI_Comm comm) {
  int rank = 0;
  MPI_Comm_rank(comm, &rank);
  std::string found;
  if (rank == 0) {
    const auto list = list_checkpoints(dir);
    if (!list.empty()) found = list.back().second.string();
  }
  unsigned long long length = found.size();
  MPI_Bcast(&length, 1, MPI_UNSIGNED_LONG_LONG, 0, comm);
  found.resize(length);
  if (length > 0) MPI_Bcast(found.data(), static_cast<int>(length), MPI_CHAR, 0, comm);
  if (found.empty()) return std::nullopt;
  return found;
}

LoadedCheckpoint read_checkpoint(const std::string& path, MPI_Comm comm) {
  int rank = 0, size = 1;
  MPI_Comm_rank(comm, &rank);
  MPI_Comm_size(comm, &size);
  output::detail::QuietHdf5Errors quiet;
  LoadedCheckpoint loaded;
  // Every rank reads its own rows with the serial driver: read-only opens of one file do not conflict.
  Handle file = output::detail::open_for_reading(path, false);
  Handle root = output::detail::checked_group(H5Gopen2(file.get(), "/", H5P_DEFAULT), path, "opening /");
  const nlohmann::json attributes = output::detail::read_attributes(root.get(), path);
  if (!attributes.contains("config") || !attributes["config"].is_object() ||
      !attributes["config"].contains("checkpoint"))
    throw std::runtime_error(path + ": not a deflect checkpoint (no checkpoint record in the config attribute)");
  const auto& record = attributes["config"]["checkpoint"];
  const auto& clock = record.at("clock");
  loaded.content.clock = {clock.at("time_s").get<double>(), clock.at("dt_s").get<double>(),
                          clock.at("largest_dt_s").get<double>(), clock.at("step").get<long>(),
                          clock.value("initial_energy_J", 0.0)};
  loaded.content.loop = record.value("loop", nlohmann::json::object());
  loaded.content.spec = record.value("spec", nlohmann::json::object());
  loaded.particle_count = attributes.at("particle_count").get<std::int64_t>();
  loaded.written_by_ranks = attributes.value("rank_count", std::int64_t{0});

  const std::int64_t total = loaded.particle_count;
  const std::int64_t first = total * rank / size;
  const std::int64_t count = total * (rank + 1) / size - first;
  Handle group = output::detail::checked_group(H5Gopen2(file.get(), "particles", H5P_DEFAULT), path,
                                               "opening /particles");
  ParticleStore& store = loaded.particles;
  store.resize_owned(static_cast<std::size_t>(count));
  read_rows(group.get(), "id", first, count, 1, H5T_NATIVE_INT64, store.get<field::GlobalId>().data(), path);
  ParticleStore::for_each_field([&](auto tag) {
    using F = decltype(tag);
    using T = typename F::type;
    if constexpr (is_restart_field<F>()) {
      auto& column = store.get<F>();
      if constexpr (is_integer_field<T>()) {
        std::vector<std::int64_t> values(static_cast<std::size_t>(count));
        read_rows(group.get(), F::name, first, count, 1, H5T_NATIVE_INT64, values.data(), path);
        for (std::int64_t i = 0; i < count; ++i) column[i] = static_cast<T>(values[i]);
      } else {
        constexpr int width = components_of<T>();
        if (stored_whole(width)) {
          std::vector<double> flat(static_cast<std::size_t>(count) * width);
          read_rows(group.get(), F::name, first, count, width, H5T_NATIVE_DOUBLE, flat.data(), path);
          for (std::int64_t i = 0; i < count; ++i)
            for (int k = 0; k < width; ++k) set_component(column[i], k, flat[i * width + k]);
        } else {
          std::vector<double> flat(static_cast<std::size_t>(count));
          for (int k = 0; k < width; ++k) {
            read_rows(group.get(), std::string(F::name) + "." + std::to_string(k), first, count, 1,
                      H5T_NATIVE_DOUBLE, flat.data(), path);
            for (std::int64_t i = 0; i < count; ++i) set_component(column[i], k, flat[i]);
          }
        }
      }
    }
  });
  return loaded;
}

}  // namespace deflect::solver
