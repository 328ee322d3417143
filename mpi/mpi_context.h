#pragma once
// Open MPI for tvcast-mpi: the world communicator, and the few collectives the decompositions use.
// MPI types stop in mpi/.
#include <string>
#include <vector>

namespace tvcast::mpi {

class Context {
 public:
  Context(int& argc, char**& argv);  // MPI_Init_thread (funneled: only this thread calls MPI)
  ~Context();                        // MPI_Finalize
  Context(const Context&) = delete;
  Context& operator=(const Context&) = delete;
  int rank() const { return rank_; }
  int size() const { return size_; }

 private:
  int rank_ = 0, size_ = 1;
};

int worldRank();
int worldSize();
// True on every rank when `failed` is true on any (MPI_Allreduce, max).
bool anyFailed(bool failed);
// Element by element the least of every rank's values (MPI_Allreduce, min; the same count on every rank).
std::vector<double> minOverRanks(std::vector<double> values);
// Rank 0's text on every rank.
std::string broadcast(const std::string& text);
// Every rank's text, on rank 0 (other ranks get an empty list).
std::vector<std::string> gather(const std::string& text);
// Bytes from every rank concatenated in rank order on rank 0 (MPI_Gatherv), with each rank's count
// in `counts` when given; `out` is left alone elsewhere.
void gatherBytes(const void* data, std::size_t bytes, std::vector<char>& out, std::vector<int>* counts = nullptr);

// This process's peak resident set (bytes; getrusage).
std::size_t peakResidentBytes();

}  // namespace tvcast::mpi
