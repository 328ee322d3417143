#include "core/sequence.h"

#include <algorithm>
#include <stdexcept>

namespace tvcast {

Sequence::Sequence(std::string name, const GridLayout& layout, std::vector<FrameTiming> timing, FrameReader reader)
    : name_(std::move(name)),
      layout_(layout),
      timing_(std::move(timing)),
      reader_(std::move(reader)) {
  if (timing_.empty()) throw std::invalid_argument("sequence '" + name_ + "' has no frames");
}

Sequence Sequence::fromFrames(std::string name, std::vector<Volume> frames, std::vector<FrameTiming> timing) {
  if (frames.empty()) throw std::invalid_argument("sequence '" + name + "' has no frames");
  for (std::size_t f = 1; f < frames.size(); ++f)
    if (!frames[f].sameGeometry(frames[0]) || frames[f].type() != frames[0].type())
      throw std::invalid_argument("sequence '" + name + "': frame " + std::to_string(f) +
                                  " differs in dims, type or geometry from frame 0");
  if (timing.empty()) timing = uniformTiming(int(frames.size()));
  if (timing.size() != frames.size())
    throw std::invalid_argument("sequence '" + name + "': " + std::to_string(timing.size()) + " frame times for " +
                                std::to_string(frames.size()) + " frames");
  auto held = std::make_shared<const std::vector<Volume>>(std::move(frames));
  const GridLayout layout = GridLayout::of((*held)[0]);
  Sequence s(std::move(name), layout, std::move(timing), [held](int f) { return (*held)[std::size_t(f)]; });
  s.held_ = std::move(held);
  return s;
}

std::shared_ptr<const Volume> Sequence::sharedFrame(int f) const {
  if (!held_ || f < 0 || f >= frameCount()) return std::make_shared<const Volume>(frame(f));
  return std::shared_ptr<const Volume>(held_, &(*held_)[std::size_t(f)]);
}

void Sequence::frameInto(int f, Volume& out) const {
  if (!into_ || f < 0 || f >= frameCount()) {
    out = frame(f);
    return;
  }
  into_(f, out);
  if (!(out.dims() == layout_.dims) || out.type() != layout_.type)
    throw std::runtime_error("sequence '" + name_ + "': frame " + std::to_string(f) + " has another layout");
  out.setWorldFromIndex(layout_.worldFromIndex);
}

Volume Sequence::frame(int f) const {
  if (f < 0 || f >= frameCount())
    throw std::out_of_range("sequence '" + name_ + "': frame " + std::to_string(f) + " out of 0.." +
                            std::to_string(frameCount() - 1));
  Volume v = reader_(f);
  if (!(v.dims() == layout_.dims) || v.type() != layout_.type)
    throw std::runtime_error("sequence '" + name_ + "': frame " + std::to_string(f) + " has another layout");
  v.setWorldFromIndex(layout_.worldFromIndex);
  return v;
}

Sequence Sequence::window(int first, int last) const {
  if (first < 0 || last >= frameCount() || first > last)
    throw std::out_of_range("sequence '" + name_ + "': frames " + std::to_string(first) + ".." + std::to_string(last) +
                            " out of 0.." + std::to_string(frameCount() - 1));
  const Sequence whole = *this;
  std::vector<FrameTiming> t(timing_.begin() + first, timing_.begin() + last + 1);
  Sequence w(name_, layout_, std::move(t), [whole, first](int f) { return whole.frame(first + f); });
  w.into_ = [whole, first](int f, Volume& out) { whole.frameInto(first + f, out); };
  w.units_ = units_;
  if (*valueRange_) w.setValueRange(**valueRange_);
  return w;
}

ValueRange Sequence::valueRange() const {
  if (!*valueRange_) {
    ValueRange r = frame(0).valueRange();
    for (int f = 1; f < frameCount(); ++f) {
      const ValueRange q = frame(f).valueRange();
      r = {std::min(r.lo, q.lo), std::max(r.hi, q.hi)};
    }
    *valueRange_ = r;
  }
  return **valueRange_;
}

std::vector<FrameTiming> uniformTiming(int frames, double duration_s) {
  std::vector<FrameTiming> t(std::size_t(std::max(frames, 0)));
  for (int f = 0; f < frames; ++f) t[std::size_t(f)] = {f * duration_s, duration_s};
  return t;
}

}  // namespace tvcast
