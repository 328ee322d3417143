#include "classify/classifier.h"

#include <algorithm>
#include <cmath>
#include <stdexcept>

namespace tvcast {

Classifier Classifier::forVoxels(const TransferFunction& tf, double step_mm, VoxelType type, ValueRange valueRange) {
  if (type == VoxelType::UInt8) return Classifier(tf, step_mm, {0.0, 255.0}, 256);
  return Classifier(tf, step_mm, valueRange, 4096);
}

Classifier::Classifier(const TransferFunction& tf, double step_mm, ValueRange domain, int entries) {
  if (entries < 2) throw std::invalid_argument("classifier needs at least 2 entries");
  if (!(step_mm > 0)) throw std::invalid_argument("classifier step must be > 0");
  n_ = entries;
  const double span = domain.hi > domain.lo ? domain.hi - domain.lo : 1.0;
  lo_ = float(domain.lo);
  scale_ = float((entries - 1) / span);
  maxU_ = float(entries - 1);
  threshold_ = float(tf.emptyThreshold);
  for (const auto& r : tf.selection) selection_.emplace_back(float(r.lo), float(r.hi));
  const double exponent = step_mm / tf.opacityUnit_mm;
  table_.resize(std::size_t(entries));
  nonzeroPrefix_.assign(std::size_t(entries) + 1, 0);
  for (int i = 0; i < entries; ++i) {
    const double v = domain.lo + i * span / (entries - 1);
    const double a0 = std::clamp(tf.opacityAt(v), 0.0, 1.0);
    const double a = a0 >= 1.0 ? 1.0 : 1.0 - std::pow(1.0 - a0, exponent);
    const glm::dvec3 c = glm::clamp(tf.colorAt(v), 0.0, 1.0) * a;
    table_[std::size_t(i)] = {float(c.x), float(c.y), float(c.z), float(a)};
    if (float(a) <= 0.0f) table_[std::size_t(i)] = {};
    nonzeroPrefix_[std::size_t(i) + 1] = nonzeroPrefix_[std::size_t(i)] + (table_[std::size_t(i)].a > 0.0f ? 1 : 0);
  }
  while (zeroUpTo_ < 255 && !mayContribute(0.0f, float(zeroUpTo_ + 1))) ++zeroUpTo_;
}

bool Classifier::tableNonzero(float lo, float hi) const {
  const float u0 = (lo - lo_) * scale_, u1 = (hi - lo_) * scale_;
  const int i0 = std::clamp(int(std::floor(u0)), 0, n_ - 1);
  const int i1 = std::clamp(int(std::ceil(u1)), 0, n_ - 1);
  if (i1 < i0) return false;
  return nonzeroPrefix_[std::size_t(i1) + 1] - nonzeroPrefix_[std::size_t(i0)] > 0;
}

bool Classifier::mayContribute(float lo, float hi) const {
  // Widened by a few ulps: an interpolated value can round just outside its voxels' range.
  const float pad = 1e-5f * (std::abs(lo) + std::abs(hi) + 1.0f);
  lo -= pad;
  hi += pad;
  if (hi < threshold_) return false;
  lo = std::max(lo, threshold_);
  if (selection_.empty()) return tableNonzero(lo, hi);
  for (const auto& r : selection_) {
    const float a = std::max(lo, r.first), b = std::min(hi, r.second);
    if (a <= b && tableNonzero(a, b)) return true;
  }
  return false;
}

}  // namespace tvcast
