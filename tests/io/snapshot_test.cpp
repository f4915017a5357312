// Snapshot round trip on one rank: values, units, ids, metadata, time and step come back as written.
#include <catch2/catch.hpp>

#include <cmath>
#include <filesystem>

#include "deflect/solver/output.hpp"
#include "io_test_support.hpp"

namespace output = deflect::solver::output;
using deflect::test_io::ScratchDirectory;

namespace {

// Every value is a distinct function of (particle id, field, component), so a row that lands under
// the wrong id, a swapped component or a swapped field all change the number that is read back.
double value_of(std::int64_t id, int field, int component) {
  return std::sin(0.37 * static_cast<double>(id) + 1.3 * field) * std::pow(10.0, field - 3) + 0.01 * component;
}

struct ParticleSet {
  std::vector<std::int64_t> ids;
  std::vector<int> components{3, 3, 1, 6, 9};
  std::vector<std::string> names{"position", "velocity", "density", "stress", "velocity_gradient"};
  std::vector<std::string> units{"m", "m s^-1", "kg m^-3", "Pa", "s^-1"};
  std::vector<std::vector<double>> values;
  std::vector<std::int64_t> material;

  explicit ParticleSet(std::vector<std::int64_t> particle_ids) : ids(std::move(particle_ids)) {
    values.resize(names.size());
    for (std::size_t f = 0; f < names.size(); ++f)
      for (const auto id : ids)
        for (int c = 0; c < components[f]; ++c) values[f].push_back(value_of(id, static_cast<int>(f), c));
    for (const auto id : ids) material.push_back(id % 3);
  }
  std::vector<output::FieldView> field_views() const {
    std::vector<output::FieldView> views;
    for (std::size_t f = 0; f < names.size(); ++f) views.push_back({names[f], units[f], components[f], values[f]});
    return views;
  }
  std::vector<output::IntFieldView> int_views() const { return {{"material", material}}; }
};

output::RunMetadata test_metadata() {
  output::RunMetadata metadata;
  metadata.config = {{"problem", {{"name", "sedov"}, {"resolution", 32}}}, {"controls", {{"t_end", 1.5e-3}}}};
  metadata.version = "0.1.0-test";
  metadata.git_revision = "abc123def456";
  metadata.problem = "sedov";
  return metadata;
}

void write(const std::string& path, const ParticleSet& set, double time, std::int64_t step,
           const output::RunMetadata& metadata = test_metadata()) {
  const auto fields = set.field_views();
  const auto int_fields = set.int_views();
  output::write_snapshot(path, MPI_COMM_SELF, time, step, set.ids, fields, int_fields, metadata);
}

}  // namespace

TEST_CASE("snapshot round trip keeps values, units, ids, metadata, time and step", "[output][snapshot]") {
  ScratchDirectory scratch;
  const std::string path = scratch.file("snapshot_0007.h5");
  const ParticleSet set({42, 3, 17, 8, 100, 0, 55});  // unsorted: the reader must sort by id
  write(path, set, 2.5e-4, 7);

  const auto snapshot = output::read_snapshot(path);
  CHECK(snapshot.time == 2.5e-4);
  CHECK(snapshot.step == 7);
  CHECK(snapshot.ids == std::vector<std::int64_t>{0, 3, 8, 17, 42, 55, 100});
  REQUIRE(snapshot.field_names == set.names);  // written order is kept
  CHECK(snapshot.units == set.units);
  CHECK(snapshot.components == set.components);
  for (std::size_t f = 0; f < set.names.size(); ++f) {
    const auto& values = snapshot.field(set.names[f]);
    REQUIRE(values.size() == snapshot.ids.size() * static_cast<std::size_t>(set.components[f]));
    for (std::size_t row = 0; row < snapshot.ids.size(); ++row)
      for (int c = 0; c < set.components[f]; ++c)
        CHECK(values[row * static_cast<std::size_t>(set.components[f]) + static_cast<std::size_t>(c)] ==
              value_of(snapshot.ids[row], static_cast<int>(f), c));
  }
  REQUIRE(snapshot.int_field_names == std::vector<std::string>{"material"});
  for (std::size_t row = 0; row < snapshot.ids.size(); ++row)
    CHECK(snapshot.int_field("material")[row] == snapshot.ids[row] % 3);

  const auto& attributes = snapshot.attributes;
  CHECK(attributes.at("config") == test_metadata().config);
  CHECK(attributes.at("version") == "0.1.0-test");
  CHECK(attributes.at("git_revision") == "abc123def456");
  CHECK(attributes.at("problem") == "sedov");
  CHECK(attributes.at("particle_count") == 7);
  CHECK(attributes.at("rank_count") == 1);
  CHECK(attributes.at("time_unit") == "s");
  CHECK(attributes.at("format") == "deflect-snapshot");
  const std::string created = attributes.at("creation_time");
  CHECK(created.size() == 20);  // 2025-01-31T12:34:56Z
  CHECK(created.back() == 'Z');

  CHECK(std::filesystem::exists(output::xdmf_path_for(path)));
  CHECK_FALSE(std::filesystem::exists(path + ".writing"));  // the temporary was renamed, not left behind
  CHECK_THROWS_AS(snapshot.field("pressure"), std::out_of_range);
}

TEST_CASE("snapshot overwrite replaces the previous file", "[output][snapshot]") {
  ScratchDirectory scratch;
  const std::string path = scratch.file("snap.h5");
  write(path, ParticleSet({1, 2, 3}), 1.0, 1);
  write(path, ParticleSet({5, 6}), 2.0, 2);
  const auto snapshot = output::read_snapshot(path);
  CHECK(snapshot.step == 2);
  CHECK(snapshot.ids == std::vector<std::int64_t>{5, 6});
}

TEST_CASE("snapshot with zero particles is a valid, empty file", "[output][snapshot]") {
  ScratchDirectory scratch;
  const std::string path = scratch.file("empty.h5");
  write(path, ParticleSet({}), 0.0, 0);
  const auto snapshot = output::read_snapshot(path);
  CHECK(snapshot.ids.empty());
  CHECK(snapshot.field_names.size() == 5);
  CHECK(snapshot.field("stress").empty());
}

TEST_CASE("snapshot keeps a config larger than HDF5's 64 KiB attribute header limit", "[output][snapshot]") {
  ScratchDirectory scratch;
  auto metadata = test_metadata();
  for (int i = 0; i < 5000; ++i) metadata.config["table"].push_back({{"index", i}, {"value", 1.0 / (i + 1)}});
  REQUIRE(metadata.config.dump().size() > 100000);
  const std::string path = scratch.file("big_config.h5");
  write(path, ParticleSet({1}), 0.0, 0, metadata);
  CHECK(output::read_snapshot(path).attributes.at("config") == metadata.config);
}

TEST_CASE("snapshot rejects inconsistent input before touching the file", "[output][snapshot]") {
  ScratchDirectory scratch;
  const std::string path = scratch.file("bad.h5");
  ParticleSet set({1, 2, 3});
  auto fields = set.field_views();
  const auto int_fields = set.int_views();
  const auto metadata = test_metadata();
  auto attempt = [&] {
    output::write_snapshot(path, MPI_COMM_SELF, 0.0, 0, set.ids, fields, int_fields, metadata);
  };

  SECTION("a field with too few values") {
    fields[2].values = fields[2].values.first(2);
    CHECK_THROWS_AS(attempt(), std::invalid_argument);
  }
  SECTION("an unsupported component count") {
    fields[1].components = 2;
    CHECK_THROWS_AS(attempt(), std::invalid_argument);
  }
  SECTION("no position field") {
    fields.erase(fields.begin());
    CHECK_THROWS_AS(attempt(), std::invalid_argument);
  }
  SECTION("a duplicated field name") {
    fields[2].name = "velocity";
    CHECK_THROWS_AS(attempt(), std::invalid_argument);
  }
  CHECK_FALSE(std::filesystem::exists(path));
  CHECK_FALSE(std::filesystem::exists(path + ".writing"));
}

TEST_CASE("snapshot I/O failures name the file", "[output][snapshot]") {
  ScratchDirectory scratch;
  const std::string path = scratch.file("no/such/directory/snap.h5");
  try {
    write(path, ParticleSet({1, 2}), 0.0, 0);
    FAIL("write_snapshot into a missing directory did not throw");
  } catch (const std::runtime_error& error) {
    CHECK_THAT(error.what(), Catch::Contains(path));
  }
  try {
    output::read_snapshot(scratch.file("missing.h5"));
    FAIL("read_snapshot of a missing file did not throw");
  } catch (const std::runtime_error& error) {
    CHECK_THAT(error.what(), Catch::Contains("missing.h5"));
  }
}
