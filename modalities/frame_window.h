#pragma once
// The frames of a study's 4D sources that one process of several reads (tvcast-mpi's time
// decomposition), and how the processes agree on what the whole files hold (docs/mpi.md).
#include <functional>
#include <limits>
#include <utility>

namespace tvcast {

// What a process's frames of one source hold: what the voxel type and value range depend on.
struct ValueSummary {
  double lo = std::numeric_limits<double>::infinity();   // smallest value, after scl_slope/scl_inter
  double hi = -std::numeric_limits<double>::infinity();  // largest
  bool integral = true;                                   // every value an integer
  bool failed = false;                                    // the process could not read its frames
  int widestType = 0;  // a frame list's widest voxel type (VoxelType as an int; the widest wins)
};

// Of a source's frames, those one process keeps and those whose values it summarizes. Inclusive
// ranges; first > last: none.
struct WindowFrames {
  int first = 0, last = -1;          // kept: the frames it may be asked for; the others throw
  int scanFirst = 0, scanLast = -1;  // summarized (and checked): the processes' ranges cover every frame
};

struct FrameWindow {
  // The frames of a source of `frames` frames this process keeps and summarizes; frames in neither
  // are never read.
  std::function<WindowFrames(int frames)> framesOf;
  // This process's summary combined with every other process's (min, max, and, or, max). Collective:
  // every process calls it once per windowed source, in the same order, even when its read failed.
  std::function<ValueSummary(const ValueSummary&)> combine;
};

}  // namespace tvcast
