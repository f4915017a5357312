#include "run/run_folder.hpp"

#include <fcntl.h>
#include <unistd.h>

#include <cerrno>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <stdexcept>

namespace deflect::solver::run {

namespace {

[[noreturn]] void fail(const std::string& path, const std::string& what) {
  throw std::runtime_error(path + ": " + what + ": " + std::strerror(errno));
}

void write_all(int fd, const std::string& text, const std::string& path) {
  std::size_t done = 0;
  while (done < text.size()) {
    const ssize_t written = ::write(fd, text.data() + done, text.size() - done);
    if (written < 0) {
      if (errno == EINTR) continue;
      fail(path, "write");
    }
    done += static_cast<std::size_t>(written);
  }
}

}  // namespace

void write_json_atomically(const std::string& path, const nlohmann::json& value) {
  const std::string temporary = path + ".writing";
  const std::string text = value.dump(2) + "\n";
  const int fd = ::open(temporary.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0644);
  if (fd < 0) fail(temporary, "open");
  try {
    write_all(fd, text, temporary);
    if (::fsync(fd) != 0) fail(temporary, "fsync");
  } catch (...) {
    ::close(fd);
    throw;
  }
  if (::close(fd) != 0) fail(temporary, "close");
  if (std::rename(temporary.c_str(), path.c_str()) != 0) fail(path, "rename");
  // The rename itself is durable only once the folder is synced.
  const std::string folder = std::filesystem::absolute(path).parent_path().string();
  const int dir = ::open(folder.c_str(), O_RDONLY | O_DIRECTORY | O_CLOEXEC);
  if (dir >= 0) {
    ::fsync(dir);
    ::close(dir);
  }
}

ProgressLine::ProgressLine(bool enabled, double t_end_s)
    : enabled_(enabled && ::isatty(STDERR_FILENO)),
      t_end_s_(t_end_s),
      start_(std::chrono::steady_clock::now()),
      last_print_(start_) {}

void ProgressLine::update(double time_s, double dt_s, long step) {
  if (!enabled_) return;
  const auto now = std::chrono::steady_clock::now();
  if (start_time_s_ < 0) {
    start_time_s_ = time_s;
    start_step_ = step;
  }
  if (printed_ && now - last_print_ < std::chrono::milliseconds(500)) return;
  last_print_ = now;
  printed_ = true;
  const double elapsed = std::chrono::duration<double>(now - start_).count();
  const double rate = elapsed > 0 ? static_cast<double>(step - start_step_) / elapsed : 0.0;
  const double progressed = time_s - start_time_s_;
  const double eta = progressed > 0 ? elapsed / progressed * (t_end_s_ - time_s) : 0.0;
  std::fprintf(stderr, "\r  t = %.4g / %.4g s  dt = %.3g s  step %ld  %.1f steps/s  ETA %.0f s   ", time_s, t_end_s_,
               dt_s, step, rate, eta);
  std::fflush(stderr);
}

void ProgressLine::finish() {
  if (enabled_ && printed_) std::fprintf(stderr, "\n");
}

}  // namespace deflect::solver::run
