#include "output/xdmf_writer.hpp"

#include <cerrno>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <stdexcept>

namespace deflect::solver::output::detail {

namespace {

std::string escape_xml(const std::string& text) {
  std::string escaped;
  escaped.reserve(text.size());
  for (const char c : text) {
    switch (c) {
      case '&': escaped += "&amp;"; break;
      case '<': escaped += "&lt;"; break;
      case '>': escaped += "&gt;"; break;
      case '"': escaped += "&quot;"; break;
      case '\'': escaped += "&apos;"; break;
      default: escaped += c;
    }
  }
  return escaped;
}

// XDMF names a field's shape by its role; 6 components are the symmetric tensor xx yy zz xy xz yz.
const char* attribute_type(int components) {
  switch (components) {
    case 1: return "Scalar";
    case 3: return "Vector";
    case 6: return "Tensor6";
    case 9: return "Tensor";
    default: return nullptr;
  }
}

std::string dimensions(std::int64_t particle_count, int components) {
  return components == 1 ? std::to_string(particle_count)
                         : std::to_string(particle_count) + " " + std::to_string(components);
}

void write_data_item(std::ostream& out, const std::string& indent, const std::string& h5_file_name,
                     std::int64_t particle_count, const XdmfField& field) {
  out << indent << "<DataItem Dimensions=\"" << dimensions(particle_count, field.components) << "\" NumberType=\""
      << (field.integer ? "Int" : "Float") << "\" Precision=\"8\" Format=\"HDF\">"
      << escape_xml(h5_file_name) << ":/particles/" << escape_xml(field.name) << "</DataItem>\n";
}

}  // namespace

void write_xdmf(const std::string& xdmf_path, const std::string& h5_file_name, double time,
                std::int64_t particle_count, const std::vector<XdmfField>& fields) {
  const XdmfField* position = nullptr;
  for (const auto& field : fields)
    if (field.name == "position" && field.components == 3 && !field.integer) position = &field;
  if (position == nullptr) throw std::runtime_error(xdmf_path + ": no 3-component float field 'position' for the Geometry");

  std::ostringstream out;
  char time_text[32];
  std::snprintf(time_text, sizeof time_text, "%.17g", time);
  out << "<?xml version=\"1.0\" encoding=\"utf-8\"?>\n"
      << "<!DOCTYPE Xdmf SYSTEM \"Xdmf.dtd\" []>\n"
      << "<Xdmf Version=\"3.0\" xmlns:xi=\"http://www.w3.org/2001/XInclude\">\n"
      << "  <Domain>\n"
      << "    <Grid Name=\"particles\" GridType=\"Uniform\">\n"
      << "      <Time Value=\"" << time_text << "\"/>\n"
      // One vertex cell per particle. The connectivity DataItem is required in practice: without it
      // ParaView's default (XDMF3) reader builds no cells, and its default representations draw nothing.
      << "      <Topology TopologyType=\"Polyvertex\" NumberOfElements=\"" << particle_count
      << "\" NodesPerElement=\"1\">\n"
      << "        <DataItem Dimensions=\"" << particle_count << "\" NumberType=\"Int\" Precision=\"8\" Format=\"HDF\">"
      << escape_xml(h5_file_name) << ":" << connectivity_dataset << "</DataItem>\n"
      << "      </Topology>\n"
      << "      <Geometry GeometryType=\"XYZ\">\n";
  write_data_item(out, "        ", h5_file_name, particle_count, *position);
  out << "      </Geometry>\n";
  for (const auto& field : fields) {
    if (&field == position) continue;
    const char* type = attribute_type(field.components);
    if (type == nullptr)
      throw std::runtime_error(xdmf_path + ": field '" + field.name + "' has " + std::to_string(field.components) +
                               " components, which XDMF cannot describe");
    out << "      <Attribute Name=\"" << escape_xml(field.name) << "\" AttributeType=\"" << type
        << "\" Center=\"Node\">\n";
    if (!field.unit.empty())
      out << "        <Information Name=\"unit\" Value=\"" << escape_xml(field.unit) << "\"/>\n";
    write_data_item(out, "        ", h5_file_name, particle_count, field);
    out << "      </Attribute>\n";
  }
  out << "    </Grid>\n  </Domain>\n</Xdmf>\n";

  const std::string temporary = xdmf_path + ".writing";
  {
    std::ofstream file(temporary, std::ios::binary | std::ios::trunc);
    if (!file) throw std::runtime_error(xdmf_path + ": cannot create " + temporary + ": " + std::strerror(errno));
    file << out.str();
    file.close();
    if (!file) throw std::runtime_error(xdmf_path + ": writing " + temporary + " failed");
  }
  std::error_code error;
  std::filesystem::rename(temporary, xdmf_path, error);
  if (error) throw std::runtime_error(xdmf_path + ": rename from " + temporary + " failed: " + error.message());
}

}  // namespace deflect::solver::output::detail
