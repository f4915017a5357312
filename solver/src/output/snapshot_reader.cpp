// read_snapshot: serial reader for the files write_snapshot produces (any rank count).
#include <algorithm>
#include <numeric>
#include <stdexcept>

#include "deflect/solver/output.hpp"
#include "output/hdf5_support.hpp"

namespace deflect::solver::output {

namespace {

using detail::check;
using detail::Handle;

// Dataset names in /particles, in creation order when the file tracks it (ours do), else by name.
std::vector<std::string> dataset_names(hid_t group, const std::string& file) {
  H5G_info_t info{};
  check(H5Gget_info(group, &info), file, "H5Gget_info(/particles)");
  const H5_index_t order = info.max_corder > 0 ? H5_INDEX_CRT_ORDER : H5_INDEX_NAME;
  std::vector<std::string> names;
  for (hsize_t i = 0; i < info.nlinks; ++i) {
    const ssize_t length = H5Lget_name_by_idx(group, ".", order, H5_ITER_INC, i, nullptr, 0, H5P_DEFAULT);
    if (length < 0) detail::throw_hdf5_error(file, "listing /particles");
    std::string name(static_cast<std::size_t>(length) + 1, '\0');
    if (H5Lget_name_by_idx(group, ".", order, H5_ITER_INC, i, name.data(), name.size(), H5P_DEFAULT) < 0)
      detail::throw_hdf5_error(file, "listing /particles");
    name.resize(static_cast<std::size_t>(length));
    names.push_back(std::move(name));
  }
  return names;
}

struct ParticleDataset {
  std::string name, unit;
  bool integer = false;
  std::size_t rows = 0;
  int components = 1;
  std::vector<double> real_values;
  std::vector<std::int64_t> integer_values;
};

ParticleDataset read_particle_dataset(hid_t group, const std::string& name, const std::string& file) {
  const std::string what = "reading /particles/" + name;
  Handle dataset = detail::checked_dataset(H5Dopen2(group, name.c_str(), H5P_DEFAULT), file, what);
  Handle type = detail::checked(H5Dget_type(dataset.get()), H5Tclose, file, what);
  Handle space = detail::checked_space(H5Dget_space(dataset.get()), file, what);
  const int rank = H5Sget_simple_extent_ndims(space.get());
  if (rank != 1 && rank != 2) throw std::runtime_error(file + ": /particles/" + name + " is not 1-D or 2-D");
  hsize_t dims[2] = {0, 1};
  check(H5Sget_simple_extent_dims(space.get(), dims, nullptr), file, what);

  ParticleDataset result;
  result.name = name;
  result.rows = dims[0];
  result.components = static_cast<int>(dims[1]);
  if (H5Aexists(dataset.get(), "unit") > 0) result.unit = detail::read_string_attribute(dataset.get(), "unit", file);
  const std::size_t count = result.rows * static_cast<std::size_t>(result.components);
  switch (H5Tget_class(type.get())) {
    case H5T_INTEGER:
      result.integer = true;
      result.integer_values.resize(count);
      if (count > 0)
        check(H5Dread(dataset.get(), H5T_NATIVE_INT64, H5S_ALL, H5S_ALL, H5P_DEFAULT, result.integer_values.data()),
              file, what);
      break;
    case H5T_FLOAT:
      result.real_values.resize(count);
      if (count > 0)
        check(H5Dread(dataset.get(), H5T_NATIVE_DOUBLE, H5S_ALL, H5S_ALL, H5P_DEFAULT, result.real_values.data()),
              file, what);
      break;
    default:
      throw std::runtime_error(file + ": /particles/" + name + " is neither integer nor floating point");
  }
  return result;
}

template <typename T>
std::vector<T> permuted(const std::vector<T>& values, const std::vector<std::size_t>& order, int components) {
  std::vector<T> result(values.size());
  const auto width = static_cast<std::size_t>(components);
  for (std::size_t row = 0; row < order.size(); ++row)
    std::copy_n(values.begin() + static_cast<std::ptrdiff_t>(order[row] * width), width,
                result.begin() + static_cast<std::ptrdiff_t>(row * width));
  return result;
}

}  // namespace

const std::vector<double>& SnapshotData::field(const std::string& name) const {
  const auto found = std::find(field_names.begin(), field_names.end(), name);
  if (found == field_names.end()) throw std::out_of_range("snapshot has no field '" + name + "'");
  return values[static_cast<std::size_t>(found - field_names.begin())];
}

const std::vector<std::int64_t>& SnapshotData::int_field(const std::string& name) const {
  const auto found = std::find(int_field_names.begin(), int_field_names.end(), name);
  if (found == int_field_names.end()) throw std::out_of_range("snapshot has no integer field '" + name + "'");
  return int_values[static_cast<std::size_t>(found - int_field_names.begin())];
}

SnapshotData read_snapshot(const std::string& h5_path) {
  detail::QuietHdf5Errors quiet;
  Handle file = detail::open_for_reading(h5_path, false);
  Handle root = detail::checked_group(H5Gopen2(file.get(), "/", H5P_DEFAULT), h5_path, "opening /");
  SnapshotData snapshot;
  snapshot.attributes = detail::read_attributes(root.get(), h5_path);
  if (!snapshot.attributes.contains("time") || !snapshot.attributes.contains("step"))
    throw std::runtime_error(h5_path + ": not a deflect snapshot (no time / step attributes)");
  snapshot.time = snapshot.attributes["time"].get<double>();
  snapshot.step = snapshot.attributes["step"].get<std::int64_t>();

  Handle particles = detail::checked_group(H5Gopen2(file.get(), "particles", H5P_DEFAULT), h5_path, "opening /particles");
  std::vector<ParticleDataset> datasets;
  for (const auto& name : dataset_names(particles.get(), h5_path))
    datasets.push_back(read_particle_dataset(particles.get(), name, h5_path));

  const auto id_dataset = std::find_if(datasets.begin(), datasets.end(), [](const auto& d) { return d.name == "id"; });
  if (id_dataset == datasets.end() || !id_dataset->integer || id_dataset->components != 1)
    throw std::runtime_error(h5_path + ": /particles/id (int64, 1-D) is missing");
  const std::vector<std::int64_t> ids_as_written = id_dataset->integer_values;

  // Rows are in rank order in the file; sorting by id makes a snapshot comparable across rank counts.
  std::vector<std::size_t> order(ids_as_written.size());
  std::iota(order.begin(), order.end(), std::size_t{0});
  std::stable_sort(order.begin(), order.end(),
                   [&](std::size_t a, std::size_t b) { return ids_as_written[a] < ids_as_written[b]; });
  snapshot.ids = permuted(ids_as_written, order, 1);

  for (auto& dataset : datasets) {
    if (dataset.name == "id") continue;
    if (dataset.rows != order.size())
      throw std::runtime_error(h5_path + ": /particles/" + dataset.name + " has " + std::to_string(dataset.rows) +
                               " rows but there are " + std::to_string(order.size()) + " ids");
    if (dataset.integer) {
      snapshot.int_field_names.push_back(dataset.name);
      snapshot.int_values.push_back(permuted(dataset.integer_values, order, dataset.components));
    } else {
      snapshot.field_names.push_back(dataset.name);
      snapshot.units.push_back(dataset.unit);
      snapshot.components.push_back(dataset.components);
      snapshot.values.push_back(permuted(dataset.real_values, order, dataset.components));
    }
  }
  return snapshot;
}

}  // namespace deflect::solver::output
