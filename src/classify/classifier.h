#pragma once
#include <utility>
#include <vector>

#include "classify/transfer_function.h"
#include "core/clamp_to_range.h"
#include "core/rgba.h"
#include "core/voxel_type.h"

namespace tvcast {

// A transfer function tabulated for one sampling step: premultiplied colour and opacity corrected
// for the step, linearly interpolated between table entries over the value domain.
class Classifier {
 public:
  Classifier() = default;
  // domain: the modality's value range; entries >= 2 (256 matches uint8 values exactly).
  Classifier(const TransferFunction& tf, double step_mm, ValueRange domain, int entries);
  // The classifier every method renders a modality's voxels with: one entry per value of uint8
  // voxels (exact), else 4096 entries over the modality's value range.
  static Classifier forVoxels(const TransferFunction& tf, double step_mm, VoxelType type, ValueRange valueRange);

  // Premultiplied RGBA of one sample of value f; exactly zero when f is empty, not selected or
  // transparent.
  Rgba classify(float f) const {
    if (!(f >= threshold_)) return {};
    if (!selection_.empty() && !selected(f)) return {};
    float u = (f - lo_) * scale_;
    u = clampToRange(u, maxU_);
    int i = int(u);
    if (i > n_ - 2) i = n_ - 2;
    const float w = u - float(i);
    const Rgba& p = table_[std::size_t(i)];
    const Rgba& q = table_[std::size_t(i) + 1];
    return {p.r + w * (q.r - p.r), p.g + w * (q.g - p.g), p.b + w * (q.b - p.b), p.a + w * (q.a - p.a)};
  }

  // False only when every value in [lo, hi] classifies to zero (conservative).
  bool mayContribute(float lo, float hi) const;

  float threshold() const { return threshold_; }

  // The tabulation classify() reads, for the SIMD sampling kernel (render/sample_kernel.h), which
  // repeats classify()'s arithmetic lane by lane.
  struct Table {
    float lo, scale, maxU, threshold;
    int entries;
    const std::pair<float, float>* selection;  // inclusive value ranges; none: every value
    int selectionCount;
    const float* rgba;  // entries x (r, g, b, a), premultiplied
    int zeroUpTo;       // zeroUpTo()
  };
  Table table() const {
    return {lo_, scale_, maxU_, threshold_, n_, selection_.data(), int(selection_.size()),
            reinterpret_cast<const float*>(table_.data()), zeroUpTo_};
  }
  // The largest integer h in 0 .. 255 with mayContribute(0, h) false (-1: none): every value in
  // [0, h] classifies to zero (the SIMD kernel's zero test on 8-bit grids, docs/exactness.md §11).
  int zeroUpTo() const { return zeroUpTo_; }

 private:
  bool selected(float f) const {
    for (const auto& r : selection_)
      if (f >= r.first && f <= r.second) return true;
    return false;
  }
  bool tableNonzero(float lo, float hi) const;

  float lo_ = 0, scale_ = 1, maxU_ = 1;
  int n_ = 2;
  float threshold_ = 0;
  std::vector<std::pair<float, float>> selection_;
  std::vector<Rgba> table_;
  int zeroUpTo_ = -1;
  std::vector<int> nonzeroPrefix_;  // nonzeroPrefix_[i] = entries with opacity > 0 among 0..i-1
};

}  // namespace tvcast
