#include "dicom_sandbox.h"

#include <fcntl.h>
#include <poll.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cstring>
#include <sstream>
#include <stdexcept>

namespace tvcast {

namespace {

void writeAll(int fd, const std::string& s) {
  const char* p = s.data();
  std::size_t left = s.size();
  while (left > 0) {
    const ssize_t n = ::write(fd, p, left);
    if (n <= 0) return;
    p += n;
    left -= std::size_t(n);
  }
}

// The child: probes files from `first` on, reporting "S <i>\n" before and "E <i> <why>\n" after
// each (why on one line, empty when the probe returned).
[[noreturn]] void child(int fd, const std::vector<std::filesystem::path>& files, std::size_t first,
                        const std::function<void(const std::filesystem::path&)>& probe) {
  for (std::size_t i = first; i < files.size(); ++i) {
    writeAll(fd, "S " + std::to_string(i) + "\n");
    std::string why;
    try {
      probe(files[i]);
    } catch (const std::exception& e) {
      why = e.what();
      if (why.empty()) why = "cannot be read";
    } catch (...) {
      why = "cannot be read (an unknown error)";
    }
    for (char& c : why)
      if (c == '\n' || c == '\r') c = ' ';
    writeAll(fd, "E " + std::to_string(i) + " " + why + "\n");
  }
  ::_exit(0);
}

}  // namespace

std::vector<std::string> probeInChildren(const std::vector<std::filesystem::path>& files,
                                         const std::function<void(const std::filesystem::path&)>& probe,
                                         double timeout_s) {
  std::vector<std::string> result(files.size());
  std::size_t next = 0;
  while (next < files.size()) {
    int fds[2];
    if (::pipe(fds) != 0) throw std::runtime_error(std::string("cannot start a child to read DICOM: ") + std::strerror(errno));
    const pid_t pid = ::fork();
    if (pid < 0) {
      ::close(fds[0]);
      ::close(fds[1]);
      throw std::runtime_error(std::string("cannot start a child to read DICOM: ") + std::strerror(errno));
    }
    if (pid == 0) {
      ::close(fds[0]);
      // What the parser prints as it dies (an assert's message) is not for the user: the parent
      // says which file and why.
      const int devnull = ::open("/dev/null", O_WRONLY);
      if (devnull >= 0) ::dup2(devnull, 2);
      child(fds[1], files, next, probe);
    }
    ::close(fds[1]);
    std::string text, line;
    long started = -1;
    bool hung = false;
    for (;;) {
      pollfd p{fds[0], POLLIN, 0};
      const int ready = ::poll(&p, 1, int(timeout_s * 1000.0));
      if (ready == 0) {  // no progress: stop it, the file it reads is refused
        ::kill(pid, SIGKILL);
        hung = true;
        break;
      }
      if (ready < 0 && errno == EINTR) continue;
      char buf[4096];
      const ssize_t n = ::read(fds[0], buf, sizeof buf);
      if (n < 0 && errno == EINTR) continue;
      if (n <= 0) break;
      text.append(buf, std::size_t(n));
      std::size_t nl;
      while ((nl = text.find('\n')) != std::string::npos) {
        line = text.substr(0, nl);
        text.erase(0, nl + 1);
        std::istringstream in(line);
        char kind = 0;
        long i = -1;
        in >> kind >> i;
        if (i < 0 || std::size_t(i) >= files.size()) continue;
        if (kind == 'S') started = i;
        if (kind == 'E') {
          std::string why;
          std::getline(in, why);
          if (!why.empty() && why[0] == ' ') why.erase(0, 1);
          result[std::size_t(i)] = why;
          next = std::size_t(i) + 1;
          started = -1;
        }
      }
    }
    ::close(fds[0]);
    int status = 0;
    while (::waitpid(pid, &status, 0) < 0 && errno == EINTR) {
    }
    if (started >= 0) {  // the child ended while reading this file
      std::string why = hung ? "the DICOM parser made no progress in " + std::to_string(int(timeout_s)) + " s"
                             : "the DICOM parser aborted";
      if (!hung && WIFSIGNALED(status)) why += " (signal " + std::to_string(WTERMSIG(status)) + ")";
      result[std::size_t(started)] = why + ": not a DICOM file tvcast can read";
      next = std::size_t(started) + 1;
    } else if (next < files.size() && (hung || !WIFEXITED(status) || WEXITSTATUS(status) != 0)) {
      // It ended between files (should not happen): refuse the next one rather than loop.
      result[next] = "the DICOM parser's process ended unexpectedly";
      ++next;
    }
  }
  return result;
}

}  // namespace tvcast
