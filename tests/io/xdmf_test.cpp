// The XDMF sidecar is well-formed XML and every DataItem points at an existing HDF5 dataset of the
// stated shape and number type, which is what ParaView's and VisIt's readers rely on.
#include <catch2/catch.hpp>
#include <hdf5.h>

#include <fstream>
#include <sstream>

#include "deflect/solver/output.hpp"
#include "io_test_support.hpp"

namespace output = deflect::solver::output;
using deflect::test_io::ScratchDirectory;
using deflect::test_io::XmlElement;
using deflect::test_io::XmlParser;

namespace {

struct DatasetShape {
  std::vector<hsize_t> dims;
  bool integer = false;
};

DatasetShape shape_of(const std::string& file, const std::string& dataset_path) {
  const hid_t h5 = H5Fopen(file.c_str(), H5F_ACC_RDONLY, H5P_DEFAULT);
  REQUIRE(h5 >= 0);
  const hid_t dataset = H5Dopen2(h5, dataset_path.c_str(), H5P_DEFAULT);
  REQUIRE(dataset >= 0);
  const hid_t space = H5Dget_space(dataset);
  const hid_t type = H5Dget_type(dataset);
  DatasetShape shape;
  shape.dims.resize(static_cast<std::size_t>(H5Sget_simple_extent_ndims(space)));
  H5Sget_simple_extent_dims(space, shape.dims.data(), nullptr);
  shape.integer = H5Tget_class(type) == H5T_INTEGER;
  H5Tclose(type);
  H5Sclose(space);
  H5Dclose(dataset);
  H5Fclose(h5);
  return shape;
}

std::vector<std::int64_t> read_int64(const std::string& file, const std::string& dataset_path) {
  const hid_t h5 = H5Fopen(file.c_str(), H5F_ACC_RDONLY, H5P_DEFAULT);
  REQUIRE(h5 >= 0);
  const hid_t dataset = H5Dopen2(h5, dataset_path.c_str(), H5P_DEFAULT);
  REQUIRE(dataset >= 0);
  const hid_t space = H5Dget_space(dataset);
  std::vector<std::int64_t> values(static_cast<std::size_t>(H5Sget_simple_extent_npoints(space)));
  CHECK(H5Dread(dataset, H5T_NATIVE_INT64, H5S_ALL, H5S_ALL, H5P_DEFAULT, values.data()) >= 0);
  H5Sclose(space);
  H5Dclose(dataset);
  H5Fclose(h5);
  return values;
}

std::vector<hsize_t> parse_dimensions(const std::string& text) {
  std::istringstream in(text);
  std::vector<hsize_t> dims;
  for (hsize_t d; in >> d;) dims.push_back(d);
  return dims;
}

// Checks one <DataItem> against the HDF5 file beside the XDMF; returns the dataset path it names.
std::string check_data_item(const XmlElement& item, const ScratchDirectory& scratch, const std::string& h5_name) {
  CHECK(item.attribute("Format") == "HDF");
  const std::string reference = item.text.substr(item.text.find_first_not_of(" \n\t"));
  const auto colon = reference.find(':');
  REQUIRE(colon != std::string::npos);
  CHECK(reference.substr(0, colon) == h5_name);  // relative, so the pair can be moved together
  std::string dataset_path = reference.substr(colon + 1);
  dataset_path.erase(dataset_path.find_last_not_of(" \n\t") + 1);
  const auto shape = shape_of(scratch.file(h5_name), dataset_path);
  CHECK(parse_dimensions(item.attribute("Dimensions")) == shape.dims);
  CHECK(item.attribute("NumberType") == (shape.integer ? "Int" : "Float"));
  CHECK(item.attribute("Precision") == "8");
  return dataset_path;
}

}  // namespace

TEST_CASE("xdmf sidecar describes every snapshot dataset", "[output][xdmf]") {
  ScratchDirectory scratch;
  const std::string h5_path = scratch.file("snap_0003.h5");
  const std::int64_t count = 5;
  std::vector<std::int64_t> ids{4, 0, 3, 1, 2};
  std::vector<double> position(3 * count, 1.0), velocity(3 * count, 2.0), density(count, 3.0), stress(6 * count, 4.0),
      gradient(9 * count, 5.0);
  std::vector<std::int64_t> material(count, 1);
  const std::vector<output::FieldView> fields{{"density", "kg m^-3", 1, density},
                                              {"position", "m", 3, position},
                                              {"velocity", "m s^-1", 3, velocity},
                                              {"stress", "Pa", 6, stress},
                                              {"velocity_gradient", "s^-1", 9, gradient}};
  const std::vector<output::IntFieldView> int_fields{{"material", material}};
  output::write_snapshot(h5_path, MPI_COMM_SELF, 0.125, 3, ids, fields, int_fields, {});

  const std::string xdmf_path = output::xdmf_path_for(h5_path);
  CHECK(xdmf_path == scratch.file("snap_0003.xdmf"));
  std::ifstream in(xdmf_path);
  REQUIRE(in);
  std::stringstream text;
  text << in.rdbuf();
  const auto root = XmlParser(text.str()).parse_document();

  REQUIRE(root->name == "Xdmf");
  CHECK((root->attribute("Version") == "3.0" || root->attribute("Version") == "2.0"));
  const auto& grid = root->only_child("Domain").only_child("Grid");
  CHECK(std::stod(grid.only_child("Time").attribute("Value")) == 0.125);
  const auto& topology = grid.only_child("Topology");
  CHECK(topology.attribute("TopologyType") == "Polyvertex");
  CHECK(topology.attribute("NumberOfElements") == std::to_string(count));
  // ParaView's XDMF3 reader builds no cells from a Polyvertex topology without connectivity.
  CHECK(topology.attribute("NodesPerElement") == "1");
  const std::string connectivity = check_data_item(topology.only_child("DataItem"), scratch, "snap_0003.h5");
  CHECK(connectivity == "/connectivity");
  CHECK(read_int64(h5_path, connectivity) == std::vector<std::int64_t>{0, 1, 2, 3, 4});

  const auto& geometry = grid.only_child("Geometry");
  CHECK(geometry.attribute("GeometryType") == "XYZ");
  CHECK(check_data_item(geometry.only_child("DataItem"), scratch, "snap_0003.h5") == "/particles/position");

  const std::map<std::string, std::string> expected_type{{"id", "Scalar"},     {"density", "Scalar"},
                                                         {"velocity", "Vector"}, {"stress", "Tensor6"},
                                                         {"velocity_gradient", "Tensor"}, {"material", "Scalar"}};
  std::map<std::string, std::string> seen_type;
  for (const XmlElement* attribute : grid.children_named("Attribute")) {
    const std::string name = attribute->attribute("Name");
    CHECK(attribute->attribute("Center") == "Node");
    CHECK(check_data_item(attribute->only_child("DataItem"), scratch, "snap_0003.h5") == "/particles/" + name);
    seen_type[name] = attribute->attribute("AttributeType");
  }
  CHECK(seen_type == expected_type);
}

TEST_CASE("the test's XML parser rejects malformed documents", "[output][xdmf]") {
  // Guards the check above: a parser that accepted anything would make it vacuous.
  CHECK_THROWS(XmlParser("<a><b></a>").parse_document());
  CHECK_THROWS(XmlParser("<a x=\"1\" x=\"2\"/>").parse_document());
  CHECK_THROWS(XmlParser("<a>&bogus;</a>").parse_document());
  CHECK_THROWS(XmlParser("<a>").parse_document());
  CHECK_NOTHROW(XmlParser("<?xml version=\"1.0\"?><!-- c --><a k='v'>x &amp; y<b/></a>").parse_document());
}
