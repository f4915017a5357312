#pragma once
// Internal helpers shared by the snapshot and history code: owning HDF5 handles, return-value checks
// that turn HDF5's error stack into an exception message, and string / JSON attribute I/O.
#include <hdf5.h>

#include <cstdint>
#include <string>
#include <utility>
#include <vector>

#include <nlohmann/json.hpp>

namespace deflect::solver::output::detail {

// While alive, HDF5 prints nothing on error (its automatic stack dump would interleave with the
// solver's log on every rank); the previous handler is restored afterwards.
class QuietHdf5Errors {
 public:
  QuietHdf5Errors();
  ~QuietHdf5Errors();
  QuietHdf5Errors(const QuietHdf5Errors&) = delete;
  QuietHdf5Errors& operator=(const QuietHdf5Errors&) = delete;

 private:
  H5E_auto2_t previous_function_ = nullptr;
  void* previous_data_ = nullptr;
};

// "<file>: <what> failed: <innermost HDF5 messages>" as std::runtime_error; clears the error stack.
[[noreturn]] void throw_hdf5_error(const std::string& file, const std::string& what);

// Owns one hid_t and closes it with the matching H5?close.
class Handle {
 public:
  using Closer = herr_t (*)(hid_t);
  Handle() = default;
  Handle(hid_t id, Closer closer) : id_(id), closer_(closer) {}
  ~Handle() { reset(); }
  Handle(Handle&& other) noexcept : id_(std::exchange(other.id_, H5I_INVALID_HID)), closer_(other.closer_) {}
  Handle& operator=(Handle&& other) noexcept {
    if (this != &other) {
      reset();
      id_ = std::exchange(other.id_, H5I_INVALID_HID);
      closer_ = other.closer_;
    }
    return *this;
  }
  Handle(const Handle&) = delete;
  Handle& operator=(const Handle&) = delete;

  hid_t get() const { return id_; }
  // Closes now and reports failure (a file's close is where buffered data is written, so it must be
  // checked, unlike the destructor's best-effort close on an error path).
  herr_t close() {
    const herr_t status = id_ >= 0 ? closer_(id_) : 0;
    id_ = H5I_INVALID_HID;
    return status;
  }
  void reset() {
    if (id_ >= 0) closer_(id_);
    id_ = H5I_INVALID_HID;
  }

 private:
  hid_t id_ = H5I_INVALID_HID;
  Closer closer_ = nullptr;
};

// Each checks the id / status and throws throw_hdf5_error(file, what) on failure.
Handle checked(hid_t id, Handle::Closer closer, const std::string& file, const std::string& what);
void check(herr_t status, const std::string& file, const std::string& what);

inline Handle checked_file(hid_t id, const std::string& file, const std::string& what) {
  return checked(id, H5Fclose, file, what);
}
inline Handle checked_group(hid_t id, const std::string& file, const std::string& what) {
  return checked(id, H5Gclose, file, what);
}
inline Handle checked_dataset(hid_t id, const std::string& file, const std::string& what) {
  return checked(id, H5Dclose, file, what);
}
inline Handle checked_space(hid_t id, const std::string& file, const std::string& what) {
  return checked(id, H5Sclose, file, what);
}
inline Handle checked_plist(hid_t id, const std::string& file, const std::string& what) {
  return checked(id, H5Pclose, file, what);
}

// Scalar attributes on any object. Strings are variable-length UTF-8, so h5py returns str and a large
// config does not hit the 64 KiB object-header limit (the text lives in the global heap).
void write_string_attribute(hid_t object, const std::string& name, const std::string& value, const std::string& file);
void write_string_array_attribute(hid_t object, const std::string& name, const std::vector<std::string>& values,
                                  const std::string& file);
void write_double_attribute(hid_t object, const std::string& name, double value, const std::string& file);
void write_int64_attribute(hid_t object, const std::string& name, std::int64_t value, const std::string& file);

// All attributes of an object as JSON: numbers as numbers, strings as strings (an attribute named
// "config" parsed as JSON), 1-D arrays as arrays.
nlohmann::json read_attributes(hid_t object, const std::string& file);
std::string read_string_attribute(hid_t object, const std::string& name, const std::string& file);
std::vector<std::string> read_string_array_attribute(hid_t object, const std::string& name, const std::string& file);

// The run metadata every deflect file carries on its root group, plus creation_time (UTC, ISO 8601).
struct MetadataStrings {
  std::string config_json, version, git_revision, problem, creation_time;
};
void write_metadata_attributes(hid_t root, const MetadataStrings& metadata, const std::string& file);
std::string utc_now_iso8601();

// Opens a file read-only with the serial driver (the library is the MPI build, so say so explicitly).
Handle open_for_reading(const std::string& file, bool swmr_read);

}  // namespace deflect::solver::output::detail
