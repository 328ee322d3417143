#pragma once
#include <filesystem>
#include <string>

namespace tvcast {

// An exclusive advisory lock (flock) on a folder or a lock file, held for the object's life, so
// that two tvcast processes never write one output folder or block store at once. The kernel
// releases it when the process ends, however it ends; a lock file (empty) stays.
class FolderLock {
 public:
  // Locks `path` without waiting: an existing folder itself, else a lock file made there if
  // needed. Throws std::runtime_error naming `what` when another process holds the lock, or
  // `path` when it cannot be opened.
  // shared: a reader's lock, which other readers share and a writer's refuses.
  FolderLock(const std::filesystem::path& path, const std::string& what, bool shared = false);
  ~FolderLock();
  FolderLock(const FolderLock&) = delete;
  FolderLock& operator=(const FolderLock&) = delete;

 private:
  int fd_ = -1;
};

}  // namespace tvcast
