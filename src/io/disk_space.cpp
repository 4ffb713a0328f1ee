// Definitions of io/disk_space.hpp.
#include "dlm/io/disk_space.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstring>
#include <fcntl.h>
#include <filesystem>
#include <sys/statvfs.h>
#include <unistd.h>
#include <vector>

namespace fs = std::filesystem;

namespace dlm {

namespace {
std::vector<SpaceReserve *> &reserves() {
  static std::vector<SpaceReserve *> all;
  return all;
}
bool g_unclosed = false;
} // namespace

double free_bytes(const std::string &path) {
  std::error_code ec;
  fs::path p = fs::absolute(path.empty() ? fs::path(".") : fs::path(path), ec);
  while (!p.empty() && !fs::exists(p, ec) && p.has_parent_path() && p.parent_path() != p)
    p = p.parent_path();
  struct statvfs s;
  if (::statvfs(p.c_str(), &s) != 0)
    return -1;
  return double(s.f_bavail) * double(s.f_frsize);
}

std::string bytes_text(double bytes) {
  return fmt::format("{:.0f} bytes ({:.2f} MiB)", bytes, bytes / 1048576.0);
}

std::string write_failure(const std::string &file, const std::string &what, double bytes, int err) {
  const double free = free_bytes(fs::path(file).parent_path().string());
  const bool full = err == ENOSPC || err == EDQUOT || (free >= 0 && bytes > 0 && free < bytes) ||
                    (free >= 0 && free < 65536);
  std::string m = fmt::format("output: writing '{}' failed ({}", file, what);
  if (bytes > 0)
    m += fmt::format(", {} needed", bytes_text(bytes));
  m += ")";
  if (full)
    m += err == EDQUOT ? ": disk quota exceeded" : ": no space left on its disk";
  else if (err != 0 && err != ENOENT)
    m += std::string(": ") + std::strerror(err);
  if (free >= 0)
    m += fmt::format("; {} free there", bytes_text(free));
  return m;
}

void SpaceReserve::hold(const std::string &path, double bytes) {
  release();
  const int fd = ::open(path.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0600);
  if (fd < 0)
    return;
  // posix_fallocate allocates the blocks (it writes zeros where the
  // filesystem cannot): a sparse file would free nothing when deleted.
  const int rc = ::posix_fallocate(fd, 0, off_t(bytes));
  ::close(fd);
  if (rc != 0) {
    ::unlink(path.c_str());
    return;
  }
  path_ = path;
  reserves().push_back(this);
}

SpaceReserve::~SpaceReserve() { release(); }

void SpaceReserve::release() {
  if (path_.empty())
    return;
  ::unlink(path_.c_str());
  path_.clear();
  auto &all = reserves();
  all.erase(std::remove(all.begin(), all.end(), this), all.end());
}

void release_reserved_space() {
  const std::vector<SpaceReserve *> all = reserves();
  for (SpaceReserve *r : all)
    r->release();
}

bool hdf5_unclosed() { return g_unclosed; }
void note_hdf5_unclosed() { g_unclosed = true; }

} // namespace dlm
