// Output files of the mrnav commands: atomic writes (a reader sees the old file or the whole new
// one) and the checks that an output directory or file can be written before any work is done.
#include "output_files.hpp"

#include <fcntl.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <filesystem>
#include <stdexcept>
#include <string>

#include "mrnav/core/error.hpp"

namespace mrnav::cli {

using mrnav::ConfigError;

void write_file_atomic(const std::string& path, const std::string& text) {
  // A temporary file per process, synced before the rename: whoever reads `path` (a resumed
  // ablation, merge, render) sees the old file or the whole new one, even after a crash.
  const std::string tmp = path + ".tmp." + std::to_string(::getpid());
  const auto fail = [&](const std::string& what) {
    const std::string why = std::strerror(errno);
    ::unlink(tmp.c_str());
    throw std::runtime_error("cannot " + what + " " + path + ": " + why);
  };
  const int fd = ::open(tmp.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0644);
  if (fd < 0) fail("write");
  for (std::size_t done = 0; done < text.size();) {
    const ssize_t n = ::write(fd, text.data() + done, text.size() - done);
    if (n < 0 && errno == EINTR) continue;
    if (n <= 0) {
      ::close(fd);
      fail("write");
    }
    done += static_cast<std::size_t>(n);
  }
  if (::fsync(fd) != 0) {
    ::close(fd);
    fail("write");
  }
  if (::close(fd) != 0) fail("write");
  if (::rename(tmp.c_str(), path.c_str()) != 0) fail("replace");
}

namespace {

/// Creates and removes a file in `dir`: whether this process may write there.
std::string write_probe(const std::filesystem::path& dir) {
  const std::string probe = (dir / (".mrnav_probe." + std::to_string(::getpid()))).string();
  const int fd = ::open(probe.c_str(), O_WRONLY | O_CREAT | O_EXCL | O_CLOEXEC, 0644);
  if (fd < 0) return std::strerror(errno);
  ::close(fd);
  ::unlink(probe.c_str());
  return {};
}

}  // namespace

void require_writable_dir(const std::string& dir, const std::string& flag) {
  std::error_code ec;
  std::filesystem::create_directories(dir, ec);
  if (ec || !std::filesystem::is_directory(dir, ec))
    throw ConfigError(flag + " " + dir + ": cannot create the directory" + (ec ? ": " + ec.message() : ""));
  const std::string why = write_probe(dir);
  if (!why.empty()) throw ConfigError(flag + " " + dir + ": the directory is not writable: " + why);
}

void require_writable_file(const std::string& path, const std::string& flag) {
  namespace fs = std::filesystem;
  std::error_code ec;
  if (fs::is_directory(path, ec)) throw ConfigError(flag + " " + path + ": is a directory, not a file");
  const fs::path parent = fs::path(path).parent_path();
  fs::create_directories(parent.empty() ? fs::path(".") : parent, ec);
  if (ec) throw ConfigError(flag + " " + path + ": cannot create its directory: " + ec.message());
  const std::string why = write_probe(parent.empty() ? fs::path(".") : parent);
  if (!why.empty()) throw ConfigError(flag + " " + path + ": its directory is not writable: " + why);
}

}  // namespace mrnav::cli
