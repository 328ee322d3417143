#include "core/child_probe.h"

#include <fcntl.h>
#include <poll.h>
#include <signal.h>
#include <sys/resource.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <cstring>
#include <sstream>
#include <stdexcept>

// Sanitizer runtimes (the fuzz and ASan builds) report a dying process through this callback; a
// child that GDCM kills must just die, so it clears it. Absent in plain builds.
extern "C" void __sanitizer_set_death_callback(void (*callback)(void)) __attribute__((weak));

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
                        const std::function<void(const std::filesystem::path&)>& probe, double cpu_s) {
  for (std::size_t i = first; i < files.size(); ++i) {
    // At most cpu_s seconds of processor time for this file (SIGXCPU past it).
    rusage ru{};
    ::getrusage(RUSAGE_SELF, &ru);
    const double used = double(ru.ru_utime.tv_sec + ru.ru_stime.tv_sec) + 1.0;
    rlimit rl{};
    ::getrlimit(RLIMIT_CPU, &rl);
    rl.rlim_cur = std::min<rlim_t>(rl.rlim_max, rlim_t(used + cpu_s));
    ::setrlimit(RLIMIT_CPU, &rl);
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

// The parent's side: the child's reports on `fd` until it closes, into result[i] and `next` (the
// file after the last one finished); `started`: the file begun and not finished (-1: none).
// Returns true when the child made no progress for timeout_s and was killed.
bool readReports(int fd, pid_t pid, double timeout_s, std::vector<std::string>& result, std::size_t& next, long& started) {
  std::string text;
  for (;;) {
    pollfd p{fd, POLLIN, 0};
    const int ready = ::poll(&p, 1, int(timeout_s * 1000.0));
    if (ready == 0) {  // no progress: stop it, the file it reads is refused
      ::kill(pid, SIGKILL);
      return true;
    }
    if (ready < 0 && errno == EINTR) continue;
    char buf[4096];
    const ssize_t n = ::read(fd, buf, sizeof buf);
    if (n < 0 && errno == EINTR) continue;
    if (n <= 0) return false;
    text.append(buf, std::size_t(n));
    std::size_t nl;
    while ((nl = text.find('\n')) != std::string::npos) {
      std::istringstream in(text.substr(0, nl));
      text.erase(0, nl + 1);
      char kind = 0;
      long i = -1;
      in >> kind >> i;
      if (i < 0 || std::size_t(i) >= result.size()) continue;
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
}

}  // namespace

std::vector<std::string> probeInChildren(const std::vector<std::filesystem::path>& files,
                                         const std::function<void(const std::filesystem::path&)>& probe,
                                         const std::string& parser, double timeout_s, double cpu_s) {
  std::vector<std::string> result(files.size());
  std::size_t next = 0;
  while (next < files.size()) {
    int fds[2];
    if (::pipe(fds) != 0) throw std::runtime_error("cannot start a child for " + parser + ": " + std::strerror(errno));
    const pid_t pid = ::fork();
    if (pid < 0) {
      ::close(fds[0]);
      ::close(fds[1]);
      throw std::runtime_error("cannot start a child for " + parser + ": " + std::strerror(errno));
    }
    if (pid == 0) {
      ::close(fds[0]);
      // What the parser prints as it dies (an assert's message) is not for the user: the parent
      // says which file and why.
      const int devnull = ::open("/dev/null", O_WRONLY);
      if (devnull >= 0) ::dup2(devnull, 2);
      // And it dies as the parser makes it die, without a crash handler's report (libFuzzer's,
      // a sanitizer's): the parent reads the signal.
      if (__sanitizer_set_death_callback) __sanitizer_set_death_callback(nullptr);
      for (const int sig : {SIGABRT, SIGSEGV, SIGBUS, SIGFPE, SIGILL}) ::signal(sig, SIG_DFL);
      child(fds[1], files, next, probe, cpu_s);
    }
    ::close(fds[1]);
    long started = -1;
    const bool hung = readReports(fds[0], pid, timeout_s, result, next, started);
    ::close(fds[0]);
    int status = 0;
    while (::waitpid(pid, &status, 0) < 0 && errno == EINTR) {
    }
    if (started >= 0) {  // the child ended while reading this file
      std::string why = hung ? parser + " made no progress in " + std::to_string(int(timeout_s)) + " s"
                             : parser + " aborted";
      if (!hung && WIFSIGNALED(status) && WTERMSIG(status) == SIGXCPU)
        why = parser + " used more than " + std::to_string(int(cpu_s)) + " s of processor time";
      else if (!hung && WIFSIGNALED(status)) why += " (signal " + std::to_string(WTERMSIG(status)) + ")";
      result[std::size_t(started)] = why + ": not a file tvcast can read";
      next = std::size_t(started) + 1;
    } else if (next < files.size() && (hung || !WIFEXITED(status) || WEXITSTATUS(status) != 0)) {
      // It ended between files (should not happen): refuse the next one rather than loop.
      result[next] = parser + "'s process ended unexpectedly";
      ++next;
    }
  }
  return result;
}

}  // namespace tvcast
