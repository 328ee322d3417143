#pragma once
// tvcast-mpi: the study's block store built by every rank together (docs/mpi.md, "The store").
#include <string>

#include "study/loaded_study.h"
#include "study/ooc_study.h"

namespace tvcast::mpi {

// What one rank did for the store.
struct StoreShare {
  bool failed = false;
  std::string error;     // this rank's own error (empty: none, or another rank's)
  int spansEncoded = 0;  // spans of all modalities this rank encoded (0: the store was current)
  double seconds = 0.0;  // the whole step, wall clock on this rank
};

// Every rank calls it, after every rank has loaded the study. When the study's store is current,
// nothing is built; otherwise rank 0 holds the store's lock alone and prepares the build folder,
// every rank encodes the time spans of its run of the study's frames (runOf, whole spans; a static
// modality's one span goes to the rank with frame 0) into that folder on the shared filesystem,
// and rank 0 merges the ranks' parts, writes the manifest and renames the folder into place. On a
// failure of any rank, no store is committed and the build folder is removed. Collective: returns
// whether every rank succeeded.
bool buildStoreOnRanks(const LoadedStudy& study, const OutOfCorePlan& plan, int rank, int ranks, StoreShare& out);

}  // namespace tvcast::mpi
