// Run under `mpiexec -np 2`: each rank writes its share of the particles into one snapshot with
// parallel HDF5; rank 0 reads it back serially and checks every id and value. Exit code 0 = pass.
#include <hdf5.h>
#include <unistd.h>

#include <cmath>
#include <cstdio>
#include <exception>
#include <filesystem>
#include <stdexcept>
#include <string>
#include <vector>

#include "deflect/solver/output.hpp"

namespace output = deflect::solver::output;

namespace {

int failures = 0;

void expect(bool condition, const std::string& what) {
  if (!condition) {
    ++failures;
    std::fprintf(stderr, "FAILED: %s\n", what.c_str());
  }
}

double position_of(std::int64_t id, int component) { return 0.5 * static_cast<double>(id) + 10.0 * component; }
double density_of(std::int64_t id) { return 2000.0 + std::cos(static_cast<double>(id)); }
double stress_of(std::int64_t id, int component) { return -1e6 * static_cast<double>(id) + component; }

struct OwnedParticles {
  std::vector<std::int64_t> ids, material;
  std::vector<double> position, density, stress;
};

// Ids are dealt round-robin (rank r owns r, r+R, ...) so the file's rank-ordered rows are not sorted
// by id and the reader's sort is exercised. owned_by_last_rank = false leaves the last rank empty.
OwnedParticles particles_for(int rank, int rank_count, std::int64_t total, bool owned_by_last_rank) {
  OwnedParticles owned;
  const int sharing = owned_by_last_rank ? rank_count : rank_count - 1;
  if (rank >= sharing) return owned;
  for (std::int64_t id = rank; id < total; id += sharing) {
    owned.ids.push_back(id);
    owned.material.push_back(id % 4);
    owned.density.push_back(density_of(id));
    for (int c = 0; c < 3; ++c) owned.position.push_back(position_of(id, c));
    for (int c = 0; c < 6; ++c) owned.stress.push_back(stress_of(id, c));
  }
  return owned;
}

void write(const std::string& path, const OwnedParticles& owned, MPI_Comm comm) {
  const std::vector<output::FieldView> fields{{"position", "m", 3, owned.position},
                                              {"density", "kg m^-3", 1, owned.density},
                                              {"stress", "Pa", 6, owned.stress}};
  const std::vector<output::IntFieldView> int_fields{{"material", owned.material}};
  output::RunMetadata metadata{{{"problem", "two_ranks"}}, "test", "none", "two_ranks"};
  output::write_snapshot(path, comm, 0.75, 12, owned.ids, fields, int_fields, metadata);
}

// The file itself must hold rank 0's rows first, then rank 1's (contiguous hyperslabs, rank order).
std::vector<std::int64_t> int64_dataset(const std::string& path, const char* name) {
  const hid_t file = H5Fopen(path.c_str(), H5F_ACC_RDONLY, H5P_DEFAULT);
  const hid_t dataset = H5Dopen2(file, name, H5P_DEFAULT);
  if (dataset < 0) {
    H5Fclose(file);
    return {};
  }
  const hid_t space = H5Dget_space(dataset);
  std::vector<std::int64_t> ids(static_cast<std::size_t>(H5Sget_simple_extent_npoints(space)));
  H5Dread(dataset, H5T_NATIVE_INT64, H5S_ALL, H5S_ALL, H5P_DEFAULT, ids.data());
  H5Sclose(space);
  H5Dclose(dataset);
  H5Fclose(file);
  return ids;
}

void check_snapshot(const std::string& path, std::int64_t total, int rank_count, bool owned_by_last_rank) {
  const auto snapshot = output::read_snapshot(path);
  expect(snapshot.time == 0.75 && snapshot.step == 12, "time and step");
  expect(snapshot.attributes.value("rank_count", -1) == rank_count, "rank_count attribute");
  expect(snapshot.attributes.value("particle_count", -1) == total, "particle_count attribute");
  expect(static_cast<std::int64_t>(snapshot.ids.size()) == total, "particle count read back");
  for (std::int64_t i = 0; i < static_cast<std::int64_t>(snapshot.ids.size()); ++i) {
    const auto row = static_cast<std::size_t>(i);
    expect(snapshot.ids[row] == i, "id " + std::to_string(i) + " present once");
    expect(snapshot.field("density")[row] == density_of(i), "density of id " + std::to_string(i));
    expect(snapshot.int_field("material")[row] == i % 4, "material of id " + std::to_string(i));
    for (int c = 0; c < 3; ++c) expect(snapshot.field("position")[3 * row + static_cast<std::size_t>(c)] == position_of(i, c), "position of id " + std::to_string(i));
    for (int c = 0; c < 6; ++c) expect(snapshot.field("stress")[6 * row + static_cast<std::size_t>(c)] == stress_of(i, c), "stress of id " + std::to_string(i));
  }
  std::vector<std::int64_t> expected_order;
  for (int rank = 0; rank < rank_count; ++rank)
    for (const auto id : particles_for(rank, rank_count, total, owned_by_last_rank).ids) expected_order.push_back(id);
  expect(int64_dataset(path, "/particles/id") == expected_order, "rows in rank order in the file");
  // The XDMF topology's connectivity numbers the file's rows 0..N-1 across the ranks' hyperslabs.
  std::vector<std::int64_t> rows(static_cast<std::size_t>(total));
  for (std::int64_t k = 0; k < total; ++k) rows[static_cast<std::size_t>(k)] = k;
  expect(int64_dataset(path, "/connectivity") == rows, "connectivity 0..N-1 in file order");
}

}  // namespace

int main(int argc, char** argv) {
  MPI_Init(&argc, &argv);
  int rank = 0, rank_count = 1;
  MPI_Comm_rank(MPI_COMM_WORLD, &rank);
  MPI_Comm_size(MPI_COMM_WORLD, &rank_count);
  if (rank_count < 2) {  // the empty-rank case needs a second rank to hold the particles
    std::fprintf(stderr, "run with at least 2 ranks (mpiexec -np 2)\n");
    MPI_Finalize();
    return 1;
  }

  std::string directory;
  if (rank == 0) {
    std::string pattern = (std::filesystem::temp_directory_path() / "deflect-mpi-io-XXXXXX").string();
    if (::mkdtemp(pattern.data()) == nullptr) MPI_Abort(MPI_COMM_WORLD, 2);
    directory = pattern;
  }
  unsigned long length = directory.size();
  MPI_Bcast(&length, 1, MPI_UNSIGNED_LONG, 0, MPI_COMM_WORLD);
  directory.resize(length);
  MPI_Bcast(directory.data(), static_cast<int>(length), MPI_CHAR, 0, MPI_COMM_WORLD);

  try {
    const std::int64_t total = 1001;  // odd: the ranks own different counts
    for (const bool owned_by_last_rank : {true, false}) {  // false: the last rank writes zero particles
      const std::string path = directory + (owned_by_last_rank ? "/shared.h5" : "/one_empty_rank.h5");
      write(path, particles_for(rank, rank_count, total, owned_by_last_rank), MPI_COMM_WORLD);
      if (rank == 0) check_snapshot(path, total, rank_count, owned_by_last_rank);
    }

    // Invalid input on one rank must fail on every rank (no deadlock in a collective HDF5 call).
    OwnedParticles owned = particles_for(rank, rank_count, total, true);
    if (rank == rank_count - 1) owned.density.pop_back();
    bool rejected = false;
    try {
      write(directory + "/invalid.h5", owned, MPI_COMM_WORLD);
    } catch (const std::invalid_argument&) {
      rejected = true;
    }
    expect(rejected, "rank " + std::to_string(rank) + " saw the invalid input rejected");
    expect(!std::filesystem::exists(directory + "/invalid.h5"), "no file for invalid input");
  } catch (const std::exception& error) {
    std::fprintf(stderr, "rank %d: unexpected exception: %s\n", rank, error.what());
    ++failures;
  }

  int total_failures = 0;
  MPI_Allreduce(&failures, &total_failures, 1, MPI_INT, MPI_SUM, MPI_COMM_WORLD);
  if (rank == 0) {
    std::error_code ignored;
    std::filesystem::remove_all(directory, ignored);
    std::printf("%s: %d failure(s) on %d ranks\n", total_failures == 0 ? "PASSED" : "FAILED", total_failures, rank_count);
  }
  MPI_Finalize();
  return total_failures == 0 ? 0 : 1;
}
