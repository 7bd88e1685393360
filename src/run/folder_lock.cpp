#include "run/folder_lock.hpp"

#include <fmt/format.h>

#include <cerrno>
#include <cstring>
#include <ctime>
#include <filesystem>
#include <system_error>

#include <fcntl.h>
#include <sys/file.h>
#include <sys/stat.h>
#include <unistd.h>

#include "grainstate/io.hpp"

namespace gs::run {
namespace fs = std::filesystem;

namespace {

std::string holder_of(int fd) {
  char buf[512] = {};
  const ssize_t n = pread(fd, buf, sizeof buf - 1, 0);
  std::string s = n > 0 ? std::string(buf, static_cast<std::size_t>(n)) : std::string();
  while (!s.empty() && (s.back() == '\n' || s.back() == '\r')) s.pop_back();
  return s.empty() ? "a process that has not yet written its name" : s;
}

// Whether `fd` is still the file at `path` (a holder that released the lock removes the file: a lock taken on
// the removed file's descriptor locks nothing).
bool is_file_at(int fd, const std::string& path) {
  struct stat a {}, b {};
  return fstat(fd, &a) == 0 && stat(path.c_str(), &b) == 0 && a.st_dev == b.st_dev && a.st_ino == b.st_ino;
}

}  // namespace

FolderLock::FolderLock(const std::string& dir, const std::string& what) : dir_(dir) {
  std::error_code ec;
  if (!fs::exists(dir, ec)) {
    fs::create_directories(dir, ec);
    if (ec) throw IoError(fmt::format("cannot create the folder '{}': {}", dir, ec.message()));
    created_dir_ = true;
  }
  path_ = (fs::path(dir) / kLockFile).string();
  for (int attempt = 0;; ++attempt) {
    fd_ = ::open(path_.c_str(), O_RDWR | O_CREAT | O_CLOEXEC, 0644);
    if (fd_ < 0) {
      const int err = errno;
      if (created_dir_) fs::remove(dir, ec);
      throw IoError(fmt::format("cannot write into the folder '{}': {}", dir, std::strerror(err)));
    }
    if (flock(fd_, LOCK_EX | LOCK_NB) != 0) {
      const std::string holder = holder_of(fd_);
      ::close(fd_);
      fd_ = -1;
      throw IoError(fmt::format("the folder '{}' is in use by {}: wait for it to end, or choose another folder",
                                dir, holder));
    }
    if (is_file_at(fd_, path_)) break;
    ::close(fd_);  // the previous holder removed the file after we opened it: lock the new one
    fd_ = -1;
    if (attempt > 100) throw IoError(fmt::format("cannot lock the folder '{}': its lock file keeps changing", dir));
  }
  const std::time_t now = std::time(nullptr);
  char when[32] = {};
  std::strftime(when, sizeof when, "%Y-%m-%d %H:%M:%S UTC", std::gmtime(&now));
  const std::string text = fmt::format("process {} ({}), since {}\n", getpid(), what, when);
  if (ftruncate(fd_, 0) != 0 || pwrite(fd_, text.data(), text.size(), 0) != static_cast<ssize_t>(text.size())) {
    const int err = errno;
    ::unlink(path_.c_str());
    ::close(fd_);
    fd_ = -1;
    if (created_dir_) fs::remove(dir, ec);
    throw IoError(fmt::format("cannot write into the folder '{}': {}", dir, std::strerror(err ? err : ENOSPC)));
  }
}

FolderLock::~FolderLock() {
  if (fd_ < 0) return;
  ::unlink(path_.c_str());  // while still holding the lock: a waiting opener sees the file change and retries
  ::close(fd_);
  std::error_code ec;
  if (created_dir_ && fs::is_empty(dir_, ec) && !ec) fs::remove(dir_, ec);
}

}  // namespace gs::run
