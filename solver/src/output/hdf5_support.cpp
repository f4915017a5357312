#include "output/hdf5_support.hpp"

#include <ctime>
#include <stdexcept>

namespace deflect::solver::output::detail {

QuietHdf5Errors::QuietHdf5Errors() {
  H5Eget_auto2(H5E_DEFAULT, &previous_function_, &previous_data_);
  H5Eset_auto2(H5E_DEFAULT, nullptr, nullptr);
}

QuietHdf5Errors::~QuietHdf5Errors() { H5Eset_auto2(H5E_DEFAULT, previous_function_, previous_data_); }

namespace {

herr_t collect_error_description(unsigned /*depth*/, const H5E_error2_t* error, void* client_data) {
  auto& descriptions = *static_cast<std::vector<std::string>*>(client_data);
  if (error->desc != nullptr && error->desc[0] != '\0') {
    std::string description = error->desc;
    if (error->func_name != nullptr) description += " (" + std::string(error->func_name) + ")";
    descriptions.push_back(std::move(description));
  }
  return 0;
}

}  // namespace

void throw_hdf5_error(const std::string& file, const std::string& what) {
  std::vector<std::string> descriptions;
  H5Ewalk2(H5E_DEFAULT, H5E_WALK_UPWARD, collect_error_description, &descriptions);
  H5Eclear2(H5E_DEFAULT);
  // Upward walk starts at the innermost cause, which is the informative one ("unable to open file:
  // No such file or directory"); three levels are enough context without the whole call chain.
  std::string message = file + ": " + what + " failed";
  for (std::size_t i = 0; i < descriptions.size() && i < 3; ++i) message += (i == 0 ? ": " : "; ") + descriptions[i];
  throw std::runtime_error(message);
}

Handle checked(hid_t id, Handle::Closer closer, const std::string& file, const std::string& what) {
  if (id < 0) throw_hdf5_error(file, what);
  return Handle(id, closer);
}

void check(herr_t status, const std::string& file, const std::string& what) {
  if (status < 0) throw_hdf5_error(file, what);
}

namespace {

Handle variable_string_type(const std::string& file) {
  Handle type = checked(H5Tcopy(H5T_C_S1), H5Tclose, file, "H5Tcopy(string)");
  check(H5Tset_size(type.get(), H5T_VARIABLE), file, "H5Tset_size(variable)");
  check(H5Tset_cset(type.get(), H5T_CSET_UTF8), file, "H5Tset_cset(UTF-8)");
  return type;
}

void write_attribute(hid_t object, const std::string& name, hid_t file_type, hid_t memory_type, hid_t space,
                     const void* data, const std::string& file) {
  const std::string what = "writing attribute '" + name + "'";
  if (H5Aexists(object, name.c_str()) > 0) check(H5Adelete(object, name.c_str()), file, what);
  Handle attribute = checked(H5Acreate2(object, name.c_str(), file_type, space, H5P_DEFAULT, H5P_DEFAULT),
                             H5Aclose, file, what);
  check(H5Awrite(attribute.get(), memory_type, data), file, what);
  check(attribute.close(), file, what);
}

}  // namespace

void write_string_attribute(hid_t object, const std::string& name, const std::string& value, const std::string& file) {
  Handle type = variable_string_type(file);
  Handle space = checked_space(H5Screate(H5S_SCALAR), file, "H5Screate(scalar)");
  const char* text = value.c_str();
  write_attribute(object, name, type.get(), type.get(), space.get(), &text, file);
}

void write_string_array_attribute(hid_t object, const std::string& name, const std::vector<std::string>& values,
                                  const std::string& file) {
  Handle type = variable_string_type(file);
  const hsize_t count = values.size();
  Handle space = checked_space(H5Screate_simple(1, &count, nullptr), file, "H5Screate_simple");
  std::vector<const char*> texts;
  texts.reserve(values.size());
  for (const auto& value : values) texts.push_back(value.c_str());
  write_attribute(object, name, type.get(), type.get(), space.get(), texts.data(), file);
}

void write_double_attribute(hid_t object, const std::string& name, double value, const std::string& file) {
  Handle space = checked_space(H5Screate(H5S_SCALAR), file, "H5Screate(scalar)");
  write_attribute(object, name, H5T_IEEE_F64LE, H5T_NATIVE_DOUBLE, space.get(), &value, file);
}

void write_int64_attribute(hid_t object, const std::string& name, std::int64_t value, const std::string& file) {
  Handle space = checked_space(H5Screate(H5S_SCALAR), file, "H5Screate(scalar)");
  write_attribute(object, name, H5T_STD_I64LE, H5T_NATIVE_INT64, space.get(), &value, file);
}

namespace {

// Reads every element of a string attribute, fixed or variable length.
std::vector<std::string> read_strings(hid_t attribute, hid_t file_type, hid_t space, const std::string& file,
                                      const std::string& what) {
  const hssize_t count = H5Sget_simple_extent_npoints(space);
  if (count < 0) throw_hdf5_error(file, what);
  std::vector<std::string> strings;
  if (H5Tis_variable_str(file_type) > 0) {
    Handle memory_type = variable_string_type(file);
    std::vector<char*> texts(static_cast<std::size_t>(count), nullptr);
    check(H5Aread(attribute, memory_type.get(), texts.data()), file, what);
    for (char* text : texts) strings.emplace_back(text != nullptr ? text : "");
#if H5_VERSION_GE(1, 12, 0)
    H5Treclaim(memory_type.get(), space, H5P_DEFAULT, texts.data());
#else
    H5Dvlen_reclaim(memory_type.get(), space, H5P_DEFAULT, texts.data());
#endif
  } else {
    const std::size_t size = H5Tget_size(file_type);
    Handle memory_type = checked(H5Tcopy(file_type), H5Tclose, file, what);
    std::vector<char> buffer(size * static_cast<std::size_t>(count) + 1, '\0');
    check(H5Aread(attribute, memory_type.get(), buffer.data()), file, what);
    for (hssize_t i = 0; i < count; ++i) {
      const char* begin = buffer.data() + static_cast<std::size_t>(i) * size;
      std::size_t length = 0;
      while (length < size && begin[length] != '\0') ++length;
      strings.emplace_back(begin, length);
    }
  }
  return strings;
}

struct AttributeReadContext {
  const std::string* file;
  nlohmann::json* result;
};

herr_t read_one_attribute(hid_t object, const char* name, const H5A_info_t* /*info*/, void* client_data) {
  auto& context = *static_cast<AttributeReadContext*>(client_data);
  const std::string& file = *context.file;
  const std::string what = std::string("reading attribute '") + name + "'";
  Handle attribute = checked(H5Aopen(object, name, H5P_DEFAULT), H5Aclose, file, what);
  Handle type = checked(H5Aget_type(attribute.get()), H5Tclose, file, what);
  Handle space = checked_space(H5Aget_space(attribute.get()), file, what);
  const bool scalar = H5Sget_simple_extent_ndims(space.get()) == 0;
  const hssize_t count = H5Sget_simple_extent_npoints(space.get());
  nlohmann::json value;
  switch (H5Tget_class(type.get())) {
    case H5T_INTEGER: {
      std::vector<std::int64_t> numbers(static_cast<std::size_t>(count));
      check(H5Aread(attribute.get(), H5T_NATIVE_INT64, numbers.data()), file, what);
      value = scalar ? nlohmann::json(numbers.at(0)) : nlohmann::json(numbers);
      break;
    }
    case H5T_FLOAT: {
      std::vector<double> numbers(static_cast<std::size_t>(count));
      check(H5Aread(attribute.get(), H5T_NATIVE_DOUBLE, numbers.data()), file, what);
      value = scalar ? nlohmann::json(numbers.at(0)) : nlohmann::json(numbers);
      break;
    }
    case H5T_STRING: {
      auto strings = read_strings(attribute.get(), type.get(), space.get(), file, what);
      value = scalar ? nlohmann::json(strings.at(0)) : nlohmann::json(strings);
      // The resolved config is stored as text so any HDF5 tool can show it; hand it back as JSON.
      if (std::string(name) == "config" && scalar) {
        auto parsed = nlohmann::json::parse(strings.at(0), nullptr, /*allow_exceptions=*/false);
        if (!parsed.is_discarded()) value = std::move(parsed);
      }
      break;
    }
    default:
      return 0;  // not one of ours; other tools may add attributes, which are not an error
  }
  (*context.result)[name] = std::move(value);
  return 0;
}

}  // namespace

nlohmann::json read_attributes(hid_t object, const std::string& file) {
  nlohmann::json result = nlohmann::json::object();
  AttributeReadContext context{&file, &result};
  // Exceptions must not cross HDF5's C frames: the callback stores the message and stops the walk.
  struct Walk {
    AttributeReadContext* context;
    std::string failure;
  } walk{&context, {}};
  const herr_t status = H5Aiterate2(
      object, H5_INDEX_NAME, H5_ITER_INC, nullptr,
      [](hid_t obj, const char* name, const H5A_info_t* info, void* data) -> herr_t {
        auto& state = *static_cast<Walk*>(data);
        try {
          return read_one_attribute(obj, name, info, state.context);
        } catch (const std::exception& error) {
          state.failure = error.what();
          return -1;
        }
      },
      &walk);
  if (!walk.failure.empty()) throw std::runtime_error(walk.failure);
  if (status < 0) throw_hdf5_error(file, "listing attributes");
  return result;
}

std::string read_string_attribute(hid_t object, const std::string& name, const std::string& file) {
  const auto strings = read_string_array_attribute(object, name, file);
  if (strings.size() != 1) throw std::runtime_error(file + ": attribute '" + name + "' is not a single string");
  return strings.front();
}

std::vector<std::string> read_string_array_attribute(hid_t object, const std::string& name, const std::string& file) {
  const std::string what = "reading attribute '" + name + "'";
  Handle attribute = checked(H5Aopen(object, name.c_str(), H5P_DEFAULT), H5Aclose, file, what);
  Handle type = checked(H5Aget_type(attribute.get()), H5Tclose, file, what);
  if (H5Tget_class(type.get()) != H5T_STRING) throw std::runtime_error(file + ": attribute '" + name + "' is not a string");
  Handle space = checked_space(H5Aget_space(attribute.get()), file, what);
  return read_strings(attribute.get(), type.get(), space.get(), file, what);
}

void write_metadata_attributes(hid_t root, const MetadataStrings& metadata, const std::string& file) {
  write_string_attribute(root, "config", metadata.config_json, file);
  write_string_attribute(root, "version", metadata.version, file);
  write_string_attribute(root, "git_revision", metadata.git_revision, file);
  write_string_attribute(root, "problem", metadata.problem, file);
  write_string_attribute(root, "creation_time", metadata.creation_time, file);
}

std::string utc_now_iso8601() {
  const std::time_t now = std::time(nullptr);
  std::tm utc{};
  gmtime_r(&now, &utc);
  char text[32];
  std::strftime(text, sizeof text, "%Y-%m-%dT%H:%M:%SZ", &utc);
  return text;
}

Handle open_for_reading(const std::string& file, bool swmr_read) {
  const unsigned flags = H5F_ACC_RDONLY | (swmr_read ? H5F_ACC_SWMR_READ : 0u);
#if H5_VERSION_GE(1, 10, 7)
  // First without the advisory lock: a reader never needs it, and file systems without flock() (some
  // Lustre / NFS mounts) would refuse the open. HDF5 refuses a second open of a file this process
  // already holds unless the locking settings match the writer's, hence the second attempt.
  std::string first_failure;
  for (const bool use_locking : {false, true}) {
    Handle access = checked_plist(H5Pcreate(H5P_FILE_ACCESS), file, "H5Pcreate(file access)");
    check(H5Pset_fapl_sec2(access.get()), file, "H5Pset_fapl_sec2");
    check(H5Pset_file_locking(access.get(), use_locking, true), file, "H5Pset_file_locking");
    const hid_t opened = H5Fopen(file.c_str(), flags, access.get());
    if (opened >= 0) return Handle(opened, H5Fclose);
    try {
      throw_hdf5_error(file, "opening for reading");
    } catch (const std::runtime_error& error) {
      if (first_failure.empty()) first_failure = error.what();
    }
  }
  throw std::runtime_error(first_failure);
#else
  Handle access = checked_plist(H5Pcreate(H5P_FILE_ACCESS), file, "H5Pcreate(file access)");
  check(H5Pset_fapl_sec2(access.get()), file, "H5Pset_fapl_sec2");
  return checked_file(H5Fopen(file.c_str(), flags, access.get()), file, "opening for reading");
#endif
}

}  // namespace deflect::solver::output::detail
