#include "mpi_context.h"

#include <mpi.h>
#include <sys/resource.h>

#include <stdexcept>

namespace tvcast::mpi {

Context::Context(int& argc, char**& argv) {
  int provided = 0;
  if (MPI_Init_thread(&argc, &argv, MPI_THREAD_FUNNELED, &provided) != MPI_SUCCESS)
    throw std::runtime_error("MPI_Init_thread failed");
  MPI_Comm_rank(MPI_COMM_WORLD, &rank_);
  MPI_Comm_size(MPI_COMM_WORLD, &size_);
}

Context::~Context() { MPI_Finalize(); }

int worldRank() {
  int r = 0;
  MPI_Comm_rank(MPI_COMM_WORLD, &r);
  return r;
}

int worldSize() {
  int n = 1;
  MPI_Comm_size(MPI_COMM_WORLD, &n);
  return n;
}

bool anyFailed(bool failed) {
  int mine = failed ? 1 : 0, any = 0;
  MPI_Allreduce(&mine, &any, 1, MPI_INT, MPI_MAX, MPI_COMM_WORLD);
  return any != 0;
}

std::vector<double> minOverRanks(std::vector<double> values) {
  std::vector<double> out(values.size());
  MPI_Allreduce(values.data(), out.data(), int(values.size()), MPI_DOUBLE, MPI_MIN, MPI_COMM_WORLD);
  return out;
}

std::string broadcast(const std::string& text) {
  int rank = 0;
  MPI_Comm_rank(MPI_COMM_WORLD, &rank);
  unsigned long long n = text.size();
  MPI_Bcast(&n, 1, MPI_UNSIGNED_LONG_LONG, 0, MPI_COMM_WORLD);
  std::string out = rank == 0 ? text : std::string(n, '\0');
  MPI_Bcast(out.data(), int(n), MPI_CHAR, 0, MPI_COMM_WORLD);
  return out;
}

void gatherBytes(const void* data, std::size_t bytes, std::vector<char>& out, std::vector<int>* countsOut) {
  int rank = 0, size = 1;
  MPI_Comm_rank(MPI_COMM_WORLD, &rank);
  MPI_Comm_size(MPI_COMM_WORLD, &size);
  if (bytes > std::size_t(1) << 30) throw std::runtime_error("MPI gather: more than 1 GiB from one rank");
  int n = int(bytes);
  std::vector<int> counts(static_cast<std::size_t>(size)), offsets(static_cast<std::size_t>(size));
  MPI_Gather(&n, 1, MPI_INT, counts.data(), 1, MPI_INT, 0, MPI_COMM_WORLD);
  long long total = 0;
  if (rank == 0) {
    for (int r = 0; r < size; ++r) offsets[std::size_t(r)] = int(total), total += counts[std::size_t(r)];
    if (total > (1LL << 31) - 1) throw std::runtime_error("MPI gather: more than 2 GiB in all");
    out.resize(std::size_t(total));
  }
  MPI_Gatherv(data, n, MPI_BYTE, rank == 0 ? out.data() : nullptr, counts.data(), offsets.data(), MPI_BYTE, 0, MPI_COMM_WORLD);
  if (countsOut) *countsOut = std::move(counts);
}

std::vector<std::string> gather(const std::string& text) {
  std::vector<char> all;
  std::vector<int> counts;
  gatherBytes(text.data(), text.size(), all, &counts);
  std::vector<std::string> out;
  if (worldRank() != 0) return out;
  std::size_t at = 0;
  for (const int n : counts) {
    out.emplace_back(all.data() + at, std::size_t(n));
    at += std::size_t(n);
  }
  return out;
}

std::size_t peakResidentBytes() {
  rusage u{};
  getrusage(RUSAGE_SELF, &u);
  return std::size_t(u.ru_maxrss) * 1024;  // kilobytes on Linux
}

}  // namespace tvcast::mpi
