#pragma once
// tvcast-mpi batch: many studies spread over the MPI ranks, one study per rank at a time.
#include <optional>
#include <string>
#include <vector>

namespace tvcast::mpi {

struct BatchJob {
  std::vector<std::string> studies;
  std::optional<std::string> out;      // DIR/<study name> per study; default each study's own
  std::optional<std::string> method;
  std::optional<int> threads;
  bool noGif = false;
};

// Studies largest first (voxels times frames of their sources, and pixels times frames), each
// given to the rank with the least work so far (the same plan on every rank). A study that fails
// is named with its rank and the others go on; 1 on every rank when any failed.
int batchOnRanks(const BatchJob& job);

// Which rank renders each study, given their costs (longest processing time first).
std::vector<int> planBatch(const std::vector<double>& costs, int ranks);

}  // namespace tvcast::mpi
