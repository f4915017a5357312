#pragma once
// Internal: the XDMF sidecar describing one snapshot's datasets for ParaView / VisIt.
#include <cstdint>
#include <string>
#include <vector>

namespace deflect::solver::output::detail {

// The int64 dataset [N] holding 0, 1, ..., N-1: the Polyvertex topology's connectivity (one vertex
// cell per particle, in file row order).
inline constexpr const char* connectivity_dataset = "/connectivity";

struct XdmfField {
  std::string name;
  std::string unit;
  int components = 1;
  bool integer = false;  // int64 dataset (ids, material ids) rather than float64
};

// Writes xdmf_path (via a temporary name and a rename). h5_file_name is how the XDMF refers to the
// HDF5 file: the bare name, so the pair can be moved or copied together. fields must contain
// "position" (3 components), which becomes the Geometry; every other field becomes an Attribute. The
// topology's connectivity is the HDF5 dataset connectivity_dataset, which write_snapshot writes.
// Throws std::runtime_error naming xdmf_path on failure.
void write_xdmf(const std::string& xdmf_path, const std::string& h5_file_name, double time,
                std::int64_t particle_count, const std::vector<XdmfField>& fields);

}  // namespace deflect::solver::output::detail
