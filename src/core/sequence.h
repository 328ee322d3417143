#pragma once
#include <functional>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "core/frame_stepper.h"
#include "core/volume.h"

namespace tvcast {

// Dims, voxel type and geometry of a grid, without its voxels.
struct GridLayout {
  Dims dims;
  VoxelType type = VoxelType::UInt8;
  glm::dmat4 worldFromIndex{1.0};
  static GridLayout of(const Volume& v) { return {v.dims(), v.type(), v.worldFromIndex()}; }
};

struct FrameTiming {
  double start_s = 0.0;     // seconds from the start of the acquisition
  double duration_s = 1.0;  // seconds
};

// The frames of one modality on one grid. Frames are produced one at a time by a reader,
// so a long 4D series need not be held whole in memory.
class Sequence {
 public:
  using FrameReader = std::function<Volume(int frame)>;

  Sequence(std::string name, const GridLayout& layout, std::vector<FrameTiming> timing, FrameReader reader);
  // A sequence over frames already in memory; all must share the first frame's layout.
  static Sequence fromFrames(std::string name, std::vector<Volume> frames, std::vector<FrameTiming> timing = {});

  const std::string& name() const { return name_; }
  int frameCount() const { return int(timing_.size()); }
  const std::vector<FrameTiming>& timing() const { return timing_; }
  const GridLayout& layout() const { return layout_; }
  const Dims& dims() const { return layout_.dims; }
  VoxelType type() const { return layout_.type; }
  const glm::dmat4& worldFromIndex() const { return layout_.worldFromIndex; }
  bool isStatic() const { return frameCount() == 1; }
  // The same frames placed elsewhere in the world (e.g. a registration applied).
  Sequence withWorldFromIndex(const glm::dmat4& worldFromIndex) const {
    Sequence s = *this;
    s.layout_.worldFromIndex = worldFromIndex;
    return s;
  }

  // The same frames with other times (as many as frames).
  Sequence withTiming(std::vector<FrameTiming> timing) const {
    Sequence s = *this;
    if (timing.size() == timing_.size()) s.timing_ = std::move(timing);
    return s;
  }

  // Frames first..last (inclusive) as a sequence of their own (frame 0 is this one's `first`),
  // read from this one when asked for; its value range this one's when known.
  Sequence window(int first, int last) const;

  // 0 <= frame < frameCount(); throws std::out_of_range otherwise.
  Volume frame(int frame) const;
  // The frame's voxels without a copy where the sequence holds them (fromFrames), else read. Its
  // geometry is the sequence's worldFromIndex(), whatever the volume says.
  std::shared_ptr<const Volume> sharedFrame(int frame) const;
  bool holdsFrames() const { return bool(held_); }
  // frame(f) into `out`, reusing its voxels' memory where the source can (setIntoReader), so a
  // renderer reading frame after frame allocates one frame's memory once.
  void frameInto(int frame, Volume& out) const;
  using FrameIntoReader = std::function<void(int frame, Volume& out)>;
  void setIntoReader(FrameIntoReader into) { into_ = std::move(into); }
  // Optional: makes a stepper of its own for each SequenceReader (window() does not keep it).
  using StepperMaker = std::function<std::unique_ptr<FrameStepper>()>;
  void setStepper(StepperMaker make) { stepper_ = std::move(make); }
  std::unique_ptr<FrameStepper> makeStepper() const { return stepper_ ? stepper_() : nullptr; }

  // Minimum and maximum over all frames: as given by the source, else found by one pass.
  ValueRange valueRange() const;
  void setValueRange(ValueRange r) { *valueRange_ = r; }

  // The values' unit as the data gives it (a BIDS sidecar's "Units", e.g. "Bq/mL"); empty: unknown.
  const std::string& units() const { return units_; }
  void setUnits(std::string units) { units_ = std::move(units); }

  // Bytes of one frame.
  std::size_t frameBytes() const { return layout_.dims.count() * bytesPerVoxel(layout_.type); }

 private:
  std::string name_;
  GridLayout layout_;
  std::vector<FrameTiming> timing_;
  std::string units_;
  FrameReader reader_;                            // reads a frame, or
  std::shared_ptr<const std::vector<Volume>> held_;  // the frames in memory
  FrameIntoReader into_;                             // optional: reads a frame into a volume
  StepperMaker stepper_;                             // optional: steps a frame from the one before
  std::shared_ptr<std::optional<ValueRange>> valueRange_ = std::make_shared<std::optional<ValueRange>>();
};

// Frame times 0, 1, 2, ... seconds with 1 s durations.
std::vector<FrameTiming> uniformTiming(int frames, double duration_s = 1.0);

}  // namespace tvcast
