// HistoryWriter: the run's time series, kept in two files that are each readable while the run goes:
// an HDF5 table appended under SWMR, and an fsync'd text sidecar that survives any crash.
#include <fcntl.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cstring>
#include <filesystem>
#include <optional>
#include <set>
#include <stdexcept>

#include "deflect/solver/output.hpp"
#include "output/hdf5_support.hpp"
#include "output/history_format.hpp"

namespace deflect::solver::output {

namespace {

using detail::check;
using detail::Handle;

constexpr hsize_t rows_per_chunk = 256;  // small enough that re-flushing the open chunk each row is cheap

void validate_columns(const std::vector<HistoryWriter::Column>& columns, const std::string& path) {
  if (columns.empty()) throw std::invalid_argument(path + ": a history needs at least one column");
  std::set<std::string> names;
  for (const auto& column : columns) {
    // The text sidecar's header is "name [unit]," so these characters would make it ambiguous.
    for (const std::string* text : {&column.name, &column.unit})
      if (text->find_first_of(",[]\n\r") != std::string::npos)
        throw std::invalid_argument(path + ": column '" + column.name + "' [" + column.unit +
                                    "] contains one of , [ ] or a line break");
    if (column.name.empty()) throw std::invalid_argument(path + ": a column has an empty name");
    if (!names.insert(column.name).second) throw std::invalid_argument(path + ": column '" + column.name + "' repeated");
  }
}

std::size_t time_column_index(const std::vector<HistoryWriter::Column>& columns, const std::string& path) {
  for (std::size_t i = 0; i < columns.size(); ++i)
    if (columns[i].name == "time" || columns[i].name == "t") return i;
  throw std::invalid_argument(path + ": resuming a history needs a column named 'time' (or 't')");
}

bool same_columns(const HistoryData& history, const std::vector<HistoryWriter::Column>& columns) {
  if (history.names.size() != columns.size() || history.units.size() != columns.size()) return false;
  for (std::size_t i = 0; i < columns.size(); ++i)
    if (history.names[i] != columns[i].name || history.units[i] != columns[i].unit) return false;
  return true;
}

// The rows a restart keeps: from whichever file holds more (after a kill -9 the .csv may be one row
// ahead of the .h5, or the .h5 unreadable), up to the checkpoint's time.
std::vector<std::vector<double>> rows_to_resume(const std::string& path, const std::vector<HistoryWriter::Column>& columns,
                                                double resume_after_time) {
  const std::size_t time_index = time_column_index(columns, path);
  const std::string csv_path = history_csv_path_for(path);
  std::optional<HistoryData> best;
  std::string problems;
  for (const bool from_csv : {true, false}) {
    if (!std::filesystem::exists(from_csv ? csv_path : path)) continue;
    try {
      HistoryData candidate = from_csv ? read_history_csv(csv_path) : read_history(path);
      if (!same_columns(candidate, columns))
        throw std::runtime_error((from_csv ? csv_path : path) + ": columns differ from this run's history columns");
      if (!best || candidate.rows.size() > best->rows.size()) best = std::move(candidate);
    } catch (const std::runtime_error& error) {
      problems += std::string(problems.empty() ? "" : "; ") + error.what();
    }
  }
  if (!best) {
    if (problems.empty()) return {};  // nothing written before the checkpoint: start afresh
    throw std::runtime_error(path + ": cannot resume the history: " + problems);
  }
  std::vector<std::vector<double>> kept;
  for (auto& row : best->rows)
    if (row[time_index] <= resume_after_time) kept.push_back(std::move(row));
  return kept;
}

void write_all(int descriptor, const std::string& text, const std::string& path) {
  std::size_t written = 0;
  while (written < text.size()) {
    const ssize_t result = ::write(descriptor, text.data() + written, text.size() - written);
    if (result < 0 && errno == EINTR) continue;
    if (result < 0) throw std::runtime_error(path + ": write failed: " + std::strerror(errno));
    written += static_cast<std::size_t>(result);
  }
}

void fsync_or_throw(int descriptor, const std::string& path) {
  if (::fsync(descriptor) != 0) throw std::runtime_error(path + ": fsync failed: " + std::strerror(errno));
}

// Makes a rename durable: the directory entry lives in the parent directory.
void fsync_directory_of(const std::string& path) {
  const auto parent = std::filesystem::absolute(path).parent_path();
  const int descriptor = ::open(parent.c_str(), O_RDONLY | O_DIRECTORY);
  if (descriptor < 0) return;  // best effort: some file systems do not allow opening directories
  ::fsync(descriptor);
  ::close(descriptor);
}

void rename_or_throw(const std::string& from, const std::string& to) {
  std::error_code error;
  std::filesystem::rename(from, to, error);
  if (error) throw std::runtime_error(to + ": rename from " + from + " failed: " + error.message());
}

// SWMR needs the newest file format; readers of a live file need HDF5 >= 1.10 (h5py >= 2.5).
Handle swmr_file_access(const std::string& path) {
  Handle access = detail::checked_plist(H5Pcreate(H5P_FILE_ACCESS), path, "H5Pcreate(file access)");
  check(H5Pset_fapl_sec2(access.get()), path, "H5Pset_fapl_sec2");
  check(H5Pset_libver_bounds(access.get(), H5F_LIBVER_LATEST, H5F_LIBVER_LATEST), path, "H5Pset_libver_bounds");
#if H5_VERSION_GE(1, 10, 7)
  check(H5Pset_file_locking(access.get(), true, true), path, "H5Pset_file_locking");
#endif
  return access;
}

}  // namespace

struct HistoryWriter::Impl {
  std::string path;
  std::string csv_path;
  std::vector<Column> columns;
  bool writer = false;
  std::size_t row_count = 0;
  Handle file;
  Handle table;
  int csv_descriptor = -1;

  // Writes a complete history (metadata, columns, rows) under a temporary name and renames it into
  // place, so a restart that is itself killed leaves the old or the new file, never a mix.
  void create_h5(const RunMetadata& metadata, const std::vector<std::vector<double>>& rows) {
    const std::string temporary = path + ".writing";
    {
      Handle access = swmr_file_access(path);
      Handle created = detail::checked_file(H5Fcreate(temporary.c_str(), H5F_ACC_TRUNC, H5P_DEFAULT, access.get()),
                                            path, "creating " + temporary);
      Handle root = detail::checked_group(H5Gopen2(created.get(), "/", H5P_DEFAULT), path, "opening /");
      detail::write_string_attribute(root.get(), "format", "deflect-history", path);
      detail::write_int64_attribute(root.get(), "format_version", detail::history_format_version, path);
      detail::write_metadata_attributes(
          root.get(),
          {metadata.config.dump(2, ' ', false, nlohmann::json::error_handler_t::replace), metadata.version,
           metadata.git_revision, metadata.problem, detail::utc_now_iso8601()},
          path);
      Handle group = detail::checked_group(
          H5Gcreate2(created.get(), detail::history_group_name, H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT), path,
          "creating /history");

      const hsize_t width = columns.size();
      const hsize_t dims[2] = {rows.size(), width};
      const hsize_t max_dims[2] = {H5S_UNLIMITED, width};
      const hsize_t chunk[2] = {rows_per_chunk, width};
      Handle space = detail::checked_space(H5Screate_simple(2, dims, max_dims), path, "H5Screate_simple(table)");
      Handle create = detail::checked_plist(H5Pcreate(H5P_DATASET_CREATE), path, "H5Pcreate(dataset)");
      check(H5Pset_chunk(create.get(), 2, chunk), path, "H5Pset_chunk");
      Handle dataset = detail::checked_dataset(H5Dcreate2(group.get(), "table", H5T_IEEE_F64LE, space.get(),
                                                          H5P_DEFAULT, create.get(), H5P_DEFAULT),
                                               path, "creating /history/table");
      std::vector<std::string> names, units;
      for (const auto& column : columns) {
        names.push_back(column.name);
        units.push_back(column.unit);
      }
      detail::write_string_array_attribute(dataset.get(), "columns", names, path);
      detail::write_string_array_attribute(dataset.get(), "units", units, path);
      if (!rows.empty()) {
        std::vector<double> flat;
        flat.reserve(rows.size() * width);
        for (const auto& row : rows) flat.insert(flat.end(), row.begin(), row.end());
        check(H5Dwrite(dataset.get(), H5T_NATIVE_DOUBLE, H5S_ALL, H5S_ALL, H5P_DEFAULT, flat.data()), path,
              "writing resumed rows");
      }
      check(dataset.close(), path, "closing /history/table");
      check(group.close(), path, "closing /history");
      check(root.close(), path, "closing /");
      check(created.close(), path, "closing " + temporary);
    }
    rename_or_throw(temporary, path);

    // Reopened for SWMR writing: from here on, readers that open with SWMR read see every flushed row.
    Handle access = swmr_file_access(path);
    file = detail::checked_file(H5Fopen(path.c_str(), H5F_ACC_RDWR | H5F_ACC_SWMR_WRITE, access.get()), path,
                                "opening for SWMR writing");
    table = detail::checked_dataset(H5Dopen2(file.get(), detail::history_table_path, H5P_DEFAULT), path,
                                    "opening /history/table");
  }

  void create_csv(const std::vector<std::vector<double>>& rows) {
    const std::string temporary = csv_path + ".writing";
    std::string text = detail::csv_header_line(columns);
    for (const auto& row : rows) text += detail::csv_row_line(row);
    const int descriptor = ::open(temporary.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0644);
    if (descriptor < 0) throw std::runtime_error(temporary + ": cannot create: " + std::strerror(errno));
    try {
      write_all(descriptor, text, temporary);
      fsync_or_throw(descriptor, temporary);
    } catch (...) {
      ::close(descriptor);
      throw;
    }
    ::close(descriptor);
    rename_or_throw(temporary, csv_path);
    fsync_directory_of(csv_path);
    csv_descriptor = ::open(csv_path.c_str(), O_WRONLY | O_APPEND | O_CLOEXEC);
    if (csv_descriptor < 0) throw std::runtime_error(csv_path + ": cannot open for appending: " + std::strerror(errno));
  }

  void append_to_h5(std::span<const double> row) {
    const hsize_t width = columns.size();
    const hsize_t new_dims[2] = {row_count + 1, width};
    check(H5Dset_extent(table.get(), new_dims), path, "extending /history/table");
    Handle file_space = detail::checked_space(H5Dget_space(table.get()), path, "H5Dget_space(table)");
    const hsize_t start[2] = {row_count, 0};
    const hsize_t count[2] = {1, width};
    check(H5Sselect_hyperslab(file_space.get(), H5S_SELECT_SET, start, nullptr, count, nullptr), path,
          "selecting the new row");
    Handle memory_space = detail::checked_space(H5Screate_simple(2, count, nullptr), path, "H5Screate_simple(row)");
    check(H5Dwrite(table.get(), H5T_NATIVE_DOUBLE, memory_space.get(), file_space.get(), H5P_DEFAULT, row.data()),
          path, "writing a history row");
    check(H5Fflush(file.get(), H5F_SCOPE_LOCAL), path, "flushing");
  }
};

HistoryWriter::HistoryWriter(const std::string& path, std::vector<Column> columns, const RunMetadata& metadata,
                             bool writer, bool resume, double resume_after_time)
    : impl_(std::make_unique<Impl>()) {
  validate_columns(columns, path);
  if (resume) time_column_index(columns, path);  // same complaint on every rank
  impl_->path = path;
  impl_->csv_path = history_csv_path_for(path);
  impl_->columns = std::move(columns);
  impl_->writer = writer;
  if (!writer) return;

  detail::QuietHdf5Errors quiet;
  const auto kept_rows =
      resume ? rows_to_resume(path, impl_->columns, resume_after_time) : std::vector<std::vector<double>>{};
  // The .csv is rebuilt first: if this restart is killed half-way, the next resume still finds every
  // kept row in whichever file has more of them.
  impl_->create_csv(kept_rows);
  impl_->create_h5(metadata, kept_rows);
  impl_->row_count = kept_rows.size();
}

HistoryWriter::~HistoryWriter() {
  if (!impl_ || !impl_->writer) return;
  detail::QuietHdf5Errors quiet;
  // A destructor cannot report failure; every row was already flushed by append(), so a failed close
  // loses nothing that a reader could have seen.
  impl_->table.reset();
  impl_->file.reset();
  if (impl_->csv_descriptor >= 0) ::close(impl_->csv_descriptor);
}

void HistoryWriter::append(std::span<const double> row) {
  if (row.size() != impl_->columns.size())
    throw std::invalid_argument(impl_->path + ": history row has " + std::to_string(row.size()) + " values for " +
                                std::to_string(impl_->columns.size()) + " columns");
  if (!impl_->writer) return;
  detail::QuietHdf5Errors quiet;
  // Text first: it is the channel that survives any crash, so it is never behind the .h5.
  write_all(impl_->csv_descriptor, detail::csv_row_line(row), impl_->csv_path);
  fsync_or_throw(impl_->csv_descriptor, impl_->csv_path);
  impl_->append_to_h5(row);
  ++impl_->row_count;
}

std::size_t HistoryWriter::rows() const { return impl_->writer ? impl_->row_count : 0; }

}  // namespace deflect::solver::output
