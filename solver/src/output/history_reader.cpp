// read_history: reads history.h5, also while a SWMR writer is appending to it or after it was killed.
#include <stdexcept>

#include "deflect/solver/output.hpp"
#include "output/hdf5_support.hpp"
#include "output/history_format.hpp"

namespace deflect::solver::output {

HistoryData read_history(const std::string& path) {
  detail::QuietHdf5Errors quiet;
  // SWMR read is what makes a live (or killed) writer's file openable; a file that was never opened
  // for SWMR writing (e.g. an older format) may refuse it, so fall back to a plain open.
  detail::Handle file;
  try {
    file = detail::open_for_reading(path, true);
  } catch (const std::runtime_error&) {
    file = detail::open_for_reading(path, false);
  }
  HistoryData history;
  {
    detail::Handle root = detail::checked_group(H5Gopen2(file.get(), "/", H5P_DEFAULT), path, "opening /");
    history.attributes = detail::read_attributes(root.get(), path);
  }
  detail::Handle table = detail::checked_dataset(H5Dopen2(file.get(), detail::history_table_path, H5P_DEFAULT), path,
                                                 std::string("opening ") + detail::history_table_path);
  history.names = detail::read_string_array_attribute(table.get(), "columns", path);
  history.units = detail::read_string_array_attribute(table.get(), "units", path);

  detail::Handle space = detail::checked_space(H5Dget_space(table.get()), path, "H5Dget_space(table)");
  hsize_t dims[2] = {0, 0};
  if (H5Sget_simple_extent_ndims(space.get()) != 2) throw std::runtime_error(path + ": history table is not 2-D");
  detail::check(H5Sget_simple_extent_dims(space.get(), dims, nullptr), path, "H5Sget_simple_extent_dims(table)");
  if (dims[1] != history.names.size() || history.units.size() != history.names.size())
    throw std::runtime_error(path + ": history table width does not match its column names");

  std::vector<double> flat(dims[0] * dims[1]);
  if (!flat.empty())
    detail::check(H5Dread(table.get(), H5T_NATIVE_DOUBLE, H5S_ALL, H5S_ALL, H5P_DEFAULT, flat.data()), path,
                  "reading the history table");
  history.rows.reserve(dims[0]);
  for (hsize_t row = 0; row < dims[0]; ++row)
    history.rows.emplace_back(flat.begin() + static_cast<std::ptrdiff_t>(row * dims[1]),
                              flat.begin() + static_cast<std::ptrdiff_t>((row + 1) * dims[1]));
  return history;
}

}  // namespace deflect::solver::output
