#include "core/folder_lock.h"

#include <fcntl.h>
#include <sys/file.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <stdexcept>

namespace tvcast {

FolderLock::FolderLock(const std::filesystem::path& lockFile, const std::string& what, bool shared) {
  std::error_code ec;
  if (std::filesystem::is_directory(lockFile, ec)) fd_ = ::open(lockFile.c_str(), O_RDONLY | O_DIRECTORY | O_CLOEXEC);
  else fd_ = ::open(lockFile.c_str(), O_RDWR | O_CREAT | O_CLOEXEC, 0644);
  if (fd_ < 0) throw std::runtime_error(lockFile.string() + ": cannot open it to lock: " + std::strerror(errno));
  if (::flock(fd_, (shared ? LOCK_SH : LOCK_EX) | LOCK_NB) != 0) {
    const int e = errno;
    ::close(fd_);
    fd_ = -1;
    if (e == EWOULDBLOCK)
      throw std::runtime_error(what + " is in use by another tvcast process (lock " + lockFile.string() +
                               "); run again when it has finished");
    throw std::runtime_error(lockFile.string() + ": cannot lock: " + std::strerror(e));
  }
}

FolderLock::~FolderLock() {
  if (fd_ >= 0) ::close(fd_);  // releases the lock
}

}  // namespace tvcast
