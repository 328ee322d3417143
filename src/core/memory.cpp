#include "core/memory.h"

#include <malloc.h>
#include <sys/resource.h>
#include <unistd.h>

#include <cstdio>
#include <stdexcept>

namespace tvcast {

void tuneAllocator() {
  mallopt(M_MMAP_THRESHOLD, 32 << 20);  // blocks below 32 MiB come from the heap and are reused
  mallopt(M_TRIM_THRESHOLD, 1 << 30);
  mallopt(M_TOP_PAD, 64 << 20);
}

void releaseFreeMemory() { malloc_trim(0); }

std::size_t physicalMemory() {
  const long pages = sysconf(_SC_PHYS_PAGES), size = sysconf(_SC_PAGE_SIZE);
  return pages > 0 && size > 0 ? std::size_t(pages) * std::size_t(size) : std::size_t(1) << 34;
}

std::size_t inputMemoryLimit() { return physicalMemory() / 10 * 8; }

std::size_t residentSetBytes() {
  releaseFreeMemory();
  long pages = 0, resident = 0;
  if (FILE* f = std::fopen("/proc/self/statm", "r")) {
    if (std::fscanf(f, "%ld %ld", &pages, &resident) != 2) resident = 0;
    std::fclose(f);
  }
  return std::size_t(resident) * std::size_t(::sysconf(_SC_PAGESIZE));
}

std::size_t peakResidentSetBytes() {
  rusage u{};
  getrusage(RUSAGE_SELF, &u);
  return std::size_t(u.ru_maxrss) * 1024;  // Linux: kilobytes
}

std::size_t parseByteSize(const std::string& text, const std::string& what) {
  std::size_t pos = 0;
  double v = 0;
  try {
    v = std::stod(text, &pos);
  } catch (const std::exception&) {
    throw std::invalid_argument(what + ": '" + text + "' is not a size (e.g. 512M, 2G)");
  }
  std::string unit = text.substr(pos);
  double scale = 1;
  if (unit == "K" || unit == "k" || unit == "KiB") scale = 1024.0;
  else if (unit == "M" || unit == "MiB") scale = 1024.0 * 1024;
  else if (unit == "G" || unit == "GiB") scale = 1024.0 * 1024 * 1024;
  else if (!unit.empty() && unit != "B") throw std::invalid_argument(what + ": unknown unit in '" + text + "' (K, M, G)");
  if (!(v > 0) || v * scale > 1e15) throw std::invalid_argument(what + ": '" + text + "' is not a usable size");
  return std::size_t(v * scale);
}

}  // namespace tvcast
