#pragma once
// tvcast-mpi render: one study's frames spread over the MPI ranks (docs/mpi.md).
#include <optional>
#include <string>

#include "command_line.h"

namespace tvcast::mpi {

enum class Decomposition {
  Time,   // contiguous runs of frames per rank (out of core: whole time spans)
  Image,  // rows of every frame per rank (sort-first), gathered on rank 0
};

struct RenderJob {
  RenderFlags flags;  // tvcast render's options
  Decomposition decomposition = Decomposition::Time;
};

// Every rank calls it; returns the exit code (0 on every rank, or 1 on every rank when any rank
// failed: rank 0 names the failed ranks with their frames or rows, and no output is committed).
int renderOnRanks(const RenderJob& job);

// Frames [first, last] cut into `ranks` contiguous runs of nearly equal length, run r for rank r
// (empty when last - first + 1 < ranks: first > last). `spanFrames` > 0: runs of whole time spans of
// that many frames (spans counted from frame 0), balanced by frames.
std::pair<int, int> runOf(int rank, int ranks, int first, int last, int spanFrames);

}  // namespace tvcast::mpi
