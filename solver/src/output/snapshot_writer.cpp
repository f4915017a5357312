// write_snapshot: one HDF5 file per snapshot, written collectively with MPI-IO, plus its XDMF sidecar.
#include <cerrno>
#include <cstring>
#include <filesystem>
#include <set>
#include <vector>
#include <stdexcept>

#include "deflect/solver/output.hpp"
#include "output/hdf5_support.hpp"
#include "output/xdmf_writer.hpp"

namespace deflect::solver::output {

namespace {

using detail::check;
using detail::Handle;

constexpr int snapshot_format_version = 1;

bool supported_components(int components) {
  return components == 1 || components == 3 || components == 6 || components == 9;
}

// Checks this rank's arguments; returns a description of the first problem, or "" when valid.
std::string validate_local_input(std::span<const std::int64_t> ids, std::span<const FieldView> fields,
                                 std::span<const IntFieldView> int_fields) {
  const std::size_t particles = ids.size();
  std::set<std::string> names{"id"};
  bool has_position = false;
  auto check_name = [&](const std::string& name) -> std::string {
    if (name.empty()) return "a field has an empty name";
    if (name.find_first_of("/:<>&\"'") != std::string::npos)
      return "field name '" + name + "' contains a character reserved by HDF5 paths or XML";
    if (!names.insert(name).second) return "field name '" + name + "' is used twice (or is the reserved 'id')";
    return {};
  };
  for (const auto& field : fields) {
    if (auto problem = check_name(field.name); !problem.empty()) return problem;
    if (!supported_components(field.components))
      return "field '" + field.name + "' has " + std::to_string(field.components) + " components (1, 3, 6 or 9)";
    if (field.values.size() != particles * static_cast<std::size_t>(field.components))
      return "field '" + field.name + "' has " + std::to_string(field.values.size()) + " values for " +
             std::to_string(particles) + " particles x " + std::to_string(field.components) + " components";
    if (field.name == "position") has_position = field.components == 3;
  }
  for (const auto& field : int_fields) {
    if (auto problem = check_name(field.name); !problem.empty()) return problem;
    if (field.values.size() != particles)
      return "integer field '" + field.name + "' has " + std::to_string(field.values.size()) + " values for " +
             std::to_string(particles) + " particles";
  }
  if (!has_position) return "no 3-component field named 'position' (the XDMF Geometry)";
  return {};
}

// Everything that must agree between ranks for the collective HDF5 calls to match up.
std::string layout_signature(std::span<const FieldView> fields, std::span<const IntFieldView> int_fields) {
  std::string signature;
  for (const auto& field : fields) signature += field.name + '\x1f' + field.unit + '\x1f' + std::to_string(field.components) + '\x1e';
  signature += '\x1d';
  for (const auto& field : int_fields) signature += field.name + '\x1e';
  return signature;
}

void broadcast_string(std::string& text, int root, MPI_Comm comm) {
  unsigned long long length = text.size();
  MPI_Bcast(&length, 1, MPI_UNSIGNED_LONG_LONG, root, comm);
  text.resize(length);
  if (length > 0) MPI_Bcast(text.data(), static_cast<int>(length), MPI_CHAR, root, comm);
}

// Makes an invalid call fail identically on every rank instead of deadlocking the others inside HDF5.
template <typename Exception>
void throw_collectively_if_any(const std::string& local_problem, MPI_Comm comm, const std::string& file) {
  int rank = 0, size = 1;
  MPI_Comm_rank(comm, &rank);
  MPI_Comm_size(comm, &size);
  const int mine = local_problem.empty() ? size : rank;
  int first_failing_rank = size;
  MPI_Allreduce(&mine, &first_failing_rank, 1, MPI_INT, MPI_MIN, comm);
  if (first_failing_rank == size) return;
  std::string problem = local_problem;
  broadcast_string(problem, first_failing_rank, comm);
  throw Exception(file + ": write_snapshot: rank " + std::to_string(first_failing_rank) + ": " + problem);
}

struct ParticleRange {
  std::int64_t offset = 0;  // this rank's first row in the file
  std::int64_t total = 0;
};

ParticleRange rank_ordered_range(std::int64_t local_count, MPI_Comm comm) {
  int rank = 0;
  MPI_Comm_rank(comm, &rank);
  ParticleRange range;
  MPI_Exscan(&local_count, &range.offset, 1, MPI_INT64_T, MPI_SUM, comm);
  if (rank == 0) range.offset = 0;  // MPI_Exscan leaves rank 0's result undefined
  MPI_Allreduce(&local_count, &range.total, 1, MPI_INT64_T, MPI_SUM, comm);
  return range;
}

// Creates <group_path><name> and writes this rank's rows [offset, offset + local) collectively.
void write_particle_dataset(hid_t group, const std::string& name, const std::string& unit, int components,
                            hid_t file_type, hid_t memory_type, const void* data, std::int64_t local_count,
                            const ParticleRange& range, hid_t transfer, const std::string& file,
                            const std::string& group_path = "/particles/") {
  const std::string what = "writing dataset " + group_path + name;
  const int rank = components == 1 ? 1 : 2;
  const hsize_t file_dims[2] = {static_cast<hsize_t>(range.total), static_cast<hsize_t>(components)};
  Handle file_space = detail::checked_space(H5Screate_simple(rank, file_dims, nullptr), file, what);
  Handle dataset = detail::checked_dataset(
      H5Dcreate2(group, name.c_str(), file_type, file_space.get(), H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT), file, what);
  detail::write_string_attribute(dataset.get(), "unit", unit, file);
  if (range.total == 0) return;  // nothing to transfer on any rank (all ranks agree on total)

  const hsize_t local_dims[2] = {static_cast<hsize_t>(local_count), static_cast<hsize_t>(components)};
  Handle memory_space = detail::checked_space(H5Screate_simple(rank, local_dims, nullptr), file, what);
  if (local_count == 0) {
    // A rank without particles still joins the collective write, with empty selections.
    check(H5Sselect_none(file_space.get()), file, what);
    check(H5Sselect_none(memory_space.get()), file, what);
  } else {
    const hsize_t start[2] = {static_cast<hsize_t>(range.offset), 0};
    check(H5Sselect_hyperslab(file_space.get(), H5S_SELECT_SET, start, nullptr, local_dims, nullptr), file, what);
  }
  static const double no_data = 0.0;  // HDF5 rejects a null buffer even for an empty selection
  check(H5Dwrite(dataset.get(), memory_type, memory_space.get(), file_space.get(), transfer,
                 data != nullptr ? data : &no_data),
        file, what);
  check(dataset.close(), file, what);
}

}  // namespace

std::string xdmf_path_for(const std::string& h5_path) {
  const std::string suffix = ".h5";
  if (h5_path.size() > suffix.size() && h5_path.compare(h5_path.size() - suffix.size(), suffix.size(), suffix) == 0)
    return h5_path.substr(0, h5_path.size() - suffix.size()) + ".xdmf";
  return h5_path + ".xdmf";
}

void write_snapshot(const std::string& h5_path, MPI_Comm comm, double time, std::int64_t step,
                    std::span<const std::int64_t> ids, std::span<const FieldView> fields,
                    std::span<const IntFieldView> int_fields, const RunMetadata& metadata) {
  detail::QuietHdf5Errors quiet;
  int rank = 0, rank_count = 1;
  MPI_Comm_rank(comm, &rank);
  MPI_Comm_size(comm, &rank_count);

  std::string problem = validate_local_input(ids, fields, int_fields);
  std::string rank0_signature = layout_signature(fields, int_fields);
  broadcast_string(rank0_signature, 0, comm);
  if (problem.empty() && rank0_signature != layout_signature(fields, int_fields))
    problem = "field names, units or component counts differ from rank 0's";
  throw_collectively_if_any<std::invalid_argument>(problem, comm, h5_path);

  // Attributes are collective metadata in parallel HDF5 and must be byte-identical on every rank,
  // so rank 0's values are the ones written.
  detail::MetadataStrings strings;
  if (rank == 0) {
    strings = {metadata.config.dump(2, ' ', false, nlohmann::json::error_handler_t::replace), metadata.version,
               metadata.git_revision, metadata.problem, detail::utc_now_iso8601()};
  }
  for (std::string* text : {&strings.config_json, &strings.version, &strings.git_revision, &strings.problem,
                            &strings.creation_time})
    broadcast_string(*text, 0, comm);
  MPI_Bcast(&time, 1, MPI_DOUBLE, 0, comm);
  MPI_Bcast(&step, 1, MPI_INT64_T, 0, comm);

  const auto local_count = static_cast<std::int64_t>(ids.size());
  const ParticleRange range = rank_ordered_range(local_count, comm);
  const std::string temporary = h5_path + ".writing";

  {
    Handle access = detail::checked_plist(H5Pcreate(H5P_FILE_ACCESS), h5_path, "H5Pcreate(file access)");
    check(H5Pset_fapl_mpio(access.get(), comm, MPI_INFO_NULL), h5_path, "H5Pset_fapl_mpio");
    check(H5Pset_coll_metadata_write(access.get(), true), h5_path, "H5Pset_coll_metadata_write");
    Handle file = detail::checked_file(H5Fcreate(temporary.c_str(), H5F_ACC_TRUNC, H5P_DEFAULT, access.get()),
                                       h5_path, "creating " + temporary);
    Handle transfer = detail::checked_plist(H5Pcreate(H5P_DATASET_XFER), h5_path, "H5Pcreate(transfer)");
    check(H5Pset_dxpl_mpio(transfer.get(), H5FD_MPIO_COLLECTIVE), h5_path, "H5Pset_dxpl_mpio(collective)");

    Handle root = detail::checked_group(H5Gopen2(file.get(), "/", H5P_DEFAULT), h5_path, "opening /");
    detail::write_string_attribute(root.get(), "format", "deflect-snapshot", h5_path);
    detail::write_int64_attribute(root.get(), "format_version", snapshot_format_version, h5_path);
    detail::write_double_attribute(root.get(), "time", time, h5_path);
    detail::write_string_attribute(root.get(), "time_unit", "s", h5_path);
    detail::write_int64_attribute(root.get(), "step", step, h5_path);
    detail::write_int64_attribute(root.get(), "particle_count", range.total, h5_path);
    detail::write_int64_attribute(root.get(), "rank_count", rank_count, h5_path);
    detail::write_metadata_attributes(root.get(), strings, h5_path);

    // Link creation order is tracked so readers list the fields in the order the solver wrote them.
    Handle group_create = detail::checked_plist(H5Pcreate(H5P_GROUP_CREATE), h5_path, "H5Pcreate(group)");
    check(H5Pset_link_creation_order(group_create.get(), H5P_CRT_ORDER_TRACKED | H5P_CRT_ORDER_INDEXED), h5_path,
          "H5Pset_link_creation_order");
    Handle particles = detail::checked_group(
        H5Gcreate2(file.get(), "particles", H5P_DEFAULT, group_create.get(), H5P_DEFAULT), h5_path,
        "creating /particles");

    write_particle_dataset(particles.get(), "id", "1", 1, H5T_STD_I64LE, H5T_NATIVE_INT64, ids.data(), local_count,
                           range, transfer.get(), h5_path);
    for (const auto& field : fields)
      write_particle_dataset(particles.get(), field.name, field.unit, field.components, H5T_IEEE_F64LE,
                             H5T_NATIVE_DOUBLE, field.values.data(), local_count, range, transfer.get(), h5_path);
    for (const auto& field : int_fields)
      write_particle_dataset(particles.get(), field.name, "1", 1, H5T_STD_I64LE, H5T_NATIVE_INT64,
                             field.values.data(), local_count, range, transfer.get(), h5_path);
    check(particles.close(), h5_path, "closing /particles");
    // The XDMF topology's connectivity: row k is vertex k. Kept outside /particles, which holds fields only.
    std::vector<std::int64_t> vertices(static_cast<std::size_t>(local_count));
    for (std::int64_t k = 0; k < local_count; ++k) vertices[static_cast<std::size_t>(k)] = range.offset + k;
    write_particle_dataset(root.get(), std::string(detail::connectivity_dataset).substr(1), "1", 1, H5T_STD_I64LE,
                           H5T_NATIVE_INT64, vertices.data(), local_count, range, transfer.get(), h5_path, "/");
    check(root.close(), h5_path, "closing /");
    check(file.close(), h5_path, "closing " + temporary);  // collective; all data is in the file after this
  }

  // Only now does the snapshot appear under its real name: a reader (or a restart after a kill) sees
  // the previous complete file or the new complete file, never a half-written one.
  std::string rename_problem;
  if (rank == 0) {
    try {
      std::error_code error;
      std::filesystem::rename(temporary, h5_path, error);
      if (error) throw std::runtime_error(h5_path + ": rename from " + temporary + " failed: " + error.message());
      std::vector<detail::XdmfField> described{{"id", "1", 1, true}};
      for (const auto& field : fields) described.push_back({field.name, field.unit, field.components, false});
      for (const auto& field : int_fields) described.push_back({field.name, "1", 1, true});
      detail::write_xdmf(xdmf_path_for(h5_path), std::filesystem::path(h5_path).filename().string(), time,
                         range.total, described);
    } catch (const std::exception& error) {
      rename_problem = error.what();
    }
  }
  broadcast_string(rename_problem, 0, comm);
  if (!rename_problem.empty()) throw std::runtime_error(rename_problem);
}

}  // namespace deflect::solver::output
