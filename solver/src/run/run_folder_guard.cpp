// check_run_folder_is_ours: a run folder may hold the user's own files too (a notes file, a picture in
// snapshots/); a fresh run clears only what deflect wrote there and refuses to start otherwise.
#include "deflect/solver/config.hpp"
#include "run/run_folder.hpp"

#include <algorithm>
#include <filesystem>
#include <fstream>

namespace deflect::solver::run {

namespace {

namespace fs = std::filesystem;

std::string head_of(const fs::path& path, std::size_t bytes) {
  std::ifstream in(path, std::ios::binary);
  std::string head(bytes, '\0');
  in.read(head.data(), static_cast<std::streamsize>(bytes));
  head.resize(static_cast<std::size_t>(std::max<std::streamsize>(in.gcount(), 0)));
  return head;
}

bool is_empty_file(const fs::path& path) {
  std::error_code ec;
  return fs::file_size(path, ec) == 0 && !ec;
}

// Every HDF5 file deflect writes starts with the signature (no user block).
bool looks_like_hdf5(const fs::path& path) {
  return head_of(path, 8) == std::string("\x89HDF\r\n\x1a\n", 8) || is_empty_file(path);
}

bool looks_like_xdmf(const fs::path& path) { return head_of(path, 512).find("<Xdmf") != std::string::npos; }

bool looks_like_json_object(const fs::path& path, std::initializer_list<const char*> any_of_keys) {
  std::ifstream in(path, std::ios::binary);
  const auto parsed = nlohmann::json::parse(in, nullptr, /*allow_exceptions=*/false);
  if (!parsed.is_object()) return false;
  return std::any_of(any_of_keys.begin(), any_of_keys.end(), [&](const char* key) { return parsed.contains(key); });
}

// "<prefix><digits><suffix>"
bool numbered(const std::string& name, const std::string& prefix, const std::string& suffix) {
  if (name.size() <= prefix.size() + suffix.size() || name.rfind(prefix, 0) != 0) return false;
  if (name.compare(name.size() - suffix.size(), suffix.size(), suffix) != 0) return false;
  const auto digits = name.substr(prefix.size(), name.size() - prefix.size() - suffix.size());
  return std::all_of(digits.begin(), digits.end(), [](char c) { return c >= '0' && c <= '9'; });
}

// A file of checkpoint/ (prefix "ckpt_") or snapshots/ (prefix "snap_") that deflect wrote.
bool is_numbered_output(const fs::path& path, const std::string& prefix) {
  const std::string name = path.filename().string();
  // A temporary of a killed writer ("<name>.writing"): never whole, so never worth keeping.
  if (name.rfind(prefix, 0) == 0 && name.find(".writing") != std::string::npos) return true;
  if (numbered(name, prefix, ".h5")) return looks_like_hdf5(path);
  if (numbered(name, prefix, ".xdmf")) return looks_like_xdmf(path);
  return false;
}

[[noreturn]] void refuse(const fs::path& path, const std::string& why) {
  throw ConfigError(path.string() + ": " + why +
                    "; deflect deletes only the files it wrote: move it away or choose another --out");
}

void check_output_folder(const fs::path& folder, const std::string& prefix) {
  std::error_code ec;
  if (!fs::exists(folder, ec)) return;
  if (!fs::is_directory(folder, ec)) refuse(folder, "not a folder (a fresh run replaces this folder)");
  for (const auto& entry : fs::directory_iterator(folder, ec)) {
    if (!entry.is_regular_file(ec) || entry.is_symlink(ec)) refuse(entry.path(), "not a file deflect wrote");
    if (!is_numbered_output(entry.path(), prefix))
      refuse(entry.path(), "not a file deflect wrote (expected " + prefix + "<number>.h5 or .xdmf)");
  }
  if (ec) throw ConfigError(folder.string() + ": cannot list the folder: " + ec.message());
}

void check_file(const fs::path& path, bool (*ours)(const fs::path&), const std::string& expected) {
  std::error_code ec;
  if (!fs::exists(fs::symlink_status(path, ec))) return;
  if (!fs::is_regular_file(fs::symlink_status(path, ec)) || !ours(path))
    refuse(path, "not a file deflect wrote (expected " + expected + ")");
}

}  // namespace

void check_run_folder_is_ours(const std::string& run_dir, const std::string& spec_path, bool restart) {
  std::error_code ec;
  const fs::path dir(run_dir);
  if (!fs::exists(dir, ec)) return;
  if (!fs::is_directory(dir, ec)) throw ConfigError(run_dir + ": --out names a file, expected a run folder");

  const fs::path run_json = dir / "run.json";
  if (fs::exists(run_json, ec) && !fs::equivalent(run_json, spec_path, ec)) {
    check_file(
        run_json, [](const fs::path& p) { return looks_like_json_object(p, {"controls", "problem"}); },
        "a run spec, which the run replaces with the resolved spec");
  }
  check_file(
      dir / "result.json", [](const fs::path& p) { return looks_like_json_object(p, {"status"}); },
      "a run's result with \"status\"");
  if (restart) return;  // a restart keeps history, checkpoints and snapshots
  check_file(dir / "history.h5", looks_like_hdf5, "an HDF5 history");
  check_file(
      dir / "history.h5.csv", [](const fs::path& p) { return head_of(p, 6) == "time [" || is_empty_file(p); },
      "the history's CSV sidecar, starting 'time [s]'");
  check_output_folder(dir / "checkpoint", "ckpt_");
  check_output_folder(dir / "snapshots", "snap_");
}

}  // namespace deflect::solver::run
