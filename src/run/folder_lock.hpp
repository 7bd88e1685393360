#pragma once
// An exclusive lock on an output folder (a run's --out, a campaign's folder), so that two processes never write
// into one folder at once.
#include <string>

namespace gs::run {

// The lock file in a locked folder (docs/scene.md): it names the holder while the lock is held.
inline constexpr const char* kLockFile = ".grainstate.lock";

// Held from construction to destruction: an advisory lock (flock) on DIR/.grainstate.lock, which the kernel
// releases when the process ends, however it ends, so a crashed holder never leaves a stale lock. Construction
// creates `dir` when it does not exist; it throws IoError naming the folder when the folder cannot be created or
// written, and naming the holder (its process id, command and start, as it recorded them) when another process
// holds the lock. Destruction removes the lock file, and the folder too when construction created it and it is
// empty then (a run refused before it wrote anything leaves nothing behind).
class FolderLock {
 public:
  // `what`: how the holder describes itself in the lock file, e.g. "grainstate run SCENE".
  FolderLock(const std::string& dir, const std::string& what);
  ~FolderLock();
  FolderLock(const FolderLock&) = delete;
  FolderLock& operator=(const FolderLock&) = delete;

 private:
  std::string dir_, path_;
  int fd_ = -1;
  bool created_dir_ = false;
};

}  // namespace gs::run
