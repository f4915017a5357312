#pragma once
// Solver output: HDF5 particle snapshots with an XDMF sidecar (ParaView / VisIt), a crash-tolerant
// time-history file, and readers for both. The module takes plain views of per-particle arrays, so it
// depends on nothing else in the solver. File layout and guarantees: docs/output.md.
// Only MPI's C API is linked (MPI::MPI_C); keep Open MPI's / MPICH's deprecated C++ bindings out, or
// their inline functions leave undefined references to libmpi_cxx in some translation units.
#ifndef OMPI_SKIP_MPICXX
#define OMPI_SKIP_MPICXX 1
#endif
#ifndef MPICH_SKIP_MPICXX
#define MPICH_SKIP_MPICXX 1
#endif
#include <mpi.h>

#include <cstdint>
#include <memory>
#include <span>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

namespace deflect::solver::output {

// Values of one per-particle field for this rank's OWNED particles, components interleaved
// (position: x0 y0 z0 x1 y1 z1 ...). components is 1 (scalar), 3 (vector), 6 (symmetric tensor
// xx yy zz xy xz yz) or 9 (full tensor, row major).
struct FieldView {
  std::string name;
  std::string unit;
  int components = 1;
  std::span<const double> values;
};
struct IntFieldView {  // e.g. material id; stored as int64, unit "1"
  std::string name;
  std::span<const std::int64_t> values;
};

struct RunMetadata {
  nlohmann::json config;     // the full resolved config of the run
  std::string version;       // deflect version
  std::string git_revision;
  std::string problem;       // e.g. "sedov"
};

// Collective over comm: every rank passes its owned particles; one file is written with parallel HDF5
// (each rank writes its contiguous hyperslab, rank order): datasets /particles/<name> shaped [N] or
// [N, components], /particles/id (int64 global ids). Root-group attributes: time [s], step,
// particle_count, rank_count, format, format_version, config (JSON string), version, git_revision,
// problem, creation_time (UTC, ISO 8601); every dataset carries a "unit" attribute.
// The file is written under a temporary name and renamed by rank 0 after closing, so a snapshot is
// whole or absent. Also writes <h5 path without .h5>.xdmf (XDMF 3, Polyvertex grid; Geometry from the
// field "position", which must exist with 3 components; one Attribute per other field and for id).
// Invalid input (mismatched sizes, unsupported component counts, fields differing between ranks)
// throws std::invalid_argument on every rank before any file is touched; I/O failures throw
// std::runtime_error naming the file.
void write_snapshot(const std::string& h5_path, MPI_Comm comm, double time, std::int64_t step,
                    std::span<const std::int64_t> ids, std::span<const FieldView> fields,
                    std::span<const IntFieldView> int_fields, const RunMetadata& metadata);

// The XDMF sidecar path write_snapshot produces for h5_path ("a/snap_0001.h5" -> "a/snap_0001.xdmf").
std::string xdmf_path_for(const std::string& h5_path);

// A time series (ARCHITECTURE §3 history.h5). Two files are kept in step:
//  - <path> (HDF5, SWMR): dataset /history/table [rows, columns] (float64), attributes "columns" and
//    "units" on it, run metadata on the root group. Flushed after every row; open it while the run
//    goes with h5py.File(path, "r", swmr=True) or read_history().
//  - <path>.csv: header "name [unit],...", one line per row (shortest exact text of each double), written with
//    one write() and fsync'd per row. This is the crash-safe channel (see docs/output.md).
// Only the rank constructed with writer = true touches the files; on other ranks append() only checks
// the row size and rows() returns 0. With resume = true an existing history (from either file,
// whichever holds more rows) is kept up to and including time <= resume_after_time, where the time
// column is the one named "time" or "t"; later rows (written after the checkpoint) are dropped.
class HistoryWriter {
 public:
  struct Column {
    std::string name;
    std::string unit;
  };
  HistoryWriter(const std::string& path, std::vector<Column> columns, const RunMetadata& metadata, bool writer,
                bool resume = false, double resume_after_time = 0.0);
  ~HistoryWriter();
  HistoryWriter(const HistoryWriter&) = delete;
  HistoryWriter& operator=(const HistoryWriter&) = delete;

  void append(std::span<const double> row);  // row.size() == columns.size(), else std::invalid_argument
  std::size_t rows() const;                  // rows in the file, resumed rows included

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

// The text sidecar path HistoryWriter keeps beside path.
std::string history_csv_path_for(const std::string& history_path);

// Readers for tests and tools (serial; any rank count wrote the file).
struct SnapshotData {
  double time = 0;
  std::int64_t step = 0;
  std::vector<std::int64_t> ids;  // ascending
  nlohmann::json attributes;      // root-group attributes; "config" parsed back into JSON
  std::vector<std::string> field_names;  // floating-point fields, in the order they were written
  std::vector<std::string> units;
  std::vector<int> components;
  std::vector<std::vector<double>> values;  // values sorted by ascending id, components interleaved
  std::vector<std::string> int_field_names;
  std::vector<std::vector<std::int64_t>> int_values;  // sorted by ascending id

  const std::vector<double>& field(const std::string& name) const;  // std::out_of_range if absent
  const std::vector<std::int64_t>& int_field(const std::string& name) const;
};
SnapshotData read_snapshot(const std::string& h5_path);

struct HistoryData {
  std::vector<std::string> names, units;
  std::vector<std::vector<double>> rows;
  nlohmann::json attributes;  // root-group attributes of the .h5; empty object for the .csv
};
HistoryData read_history(const std::string& path);      // reads the .h5 (also while it is being written)
// Reads the .csv sidecar (path may be the sidecar itself or the history .h5 path beside it), ignoring an
// unterminated last line (a row still being written, or cut by a crash).
HistoryData read_history_csv(const std::string& path);

}  // namespace deflect::solver::output
