#include "core/sequence_reader.h"

#include <stdexcept>
#include <string>

namespace tvcast {

SequenceReader::SequenceReader(Sequence seq) : seq_(std::move(seq)), stepper_(seq_.makeStepper()) {}

const Volume& SequenceReader::read(int f) {
  if (f == held_) return volume_;
  if (f < 0 || f >= seq_.frameCount())
    throw std::out_of_range("sequence '" + seq_.name() + "': frame " + std::to_string(f) + " out of 0.." +
                            std::to_string(seq_.frameCount() - 1));
  const int held = held_;
  held_ = -1;  // until the volume is whole again (a read that throws leaves it partly written)
  if (!stepper_) {
    seq_.frameInto(f, volume_);
  } else {
    stepper_->readInto(f, volume_, held);
    if (!(volume_.dims() == seq_.dims()) || volume_.type() != seq_.type())
      throw std::runtime_error("sequence '" + seq_.name() + "': frame " + std::to_string(f) + " has another layout");
    volume_.setWorldFromIndex(seq_.worldFromIndex());
  }
  held_ = f;
  return volume_;
}

}  // namespace tvcast
