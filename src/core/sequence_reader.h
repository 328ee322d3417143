#pragma once
#include <memory>

#include "core/frame_stepper.h"
#include "core/sequence.h"

namespace tvcast {

// Reads one sequence's frames, in any order, into the volume it keeps: each from the frame it
// holds where the sequence's source can step (Sequence::setStepper; forward steps are the cheap
// ones), else by Sequence::frameInto. A frame asked for again is not read again. For one thread.
class SequenceReader {
 public:
  explicit SequenceReader(Sequence seq);
  // Frame f (0 <= f < frames, else std::out_of_range) with the sequence's geometry; the
  // reference stays valid, and the volume this frame, until the next read.
  const Volume& read(int f);
  // The frame read last (-1: none yet) and its volume.
  int held() const { return held_; }
  const Volume& volume() const { return volume_; }
  const Sequence& sequence() const { return seq_; }

 private:
  Sequence seq_;
  std::unique_ptr<FrameStepper> stepper_;
  Volume volume_;
  int held_ = -1;
};

}  // namespace tvcast
