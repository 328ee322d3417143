#pragma once
#include "core/volume.h"

namespace tvcast {

// A sequence source's way of reading a frame from the one read before it (Sequence::setStepper).
// The TRL's decoded frames step cursors of the stepper's own: a frame then costs the words whose
// voxels change on the way, not a walk of every changing voxel's codes from frame 0.
class FrameStepper {
 public:
  virtual ~FrameStepper() = default;
  // Makes `out` frame t (0 <= t < frames), voxels only (the caller sets the geometry). held: the
  // frame `out` holds as this stepper last wrote it, or -1 when it holds anything else.
  virtual void readInto(int t, Volume& out, int held) = 0;
};

}  // namespace tvcast
