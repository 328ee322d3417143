#include "caster.h"

#include <climits>

#include "compositing.h"
#include <cmath>

namespace tvcast {

IndexRay toIndexRay(const Ray& ray, const glm::dmat4& indexFromWorld, double step_mm) {
  IndexRay r;
  r.o = glm::dvec3(indexFromWorld * glm::dvec4(ray.origin, 1.0));
  r.d = glm::dvec3(indexFromWorld * glm::dvec4(ray.direction * step_mm, 0.0));
  r.of = glm::vec3(r.o);
  r.df = glm::vec3(r.d);
  return r;
}

SampleRange samplesInBox(const IndexRay& ray, const Box& box) {
  const auto hit = intersect(box, ray.o, ray.d, 0.0);
  if (!hit) return {};
  const double lo = std::ceil(hit->t0), hi = std::floor(hit->t1);
  if (lo > hi || lo > double(INT_MAX)) return {};
  return {int(lo), hi > double(INT_MAX - 1) ? INT_MAX - 1 : int(hi)};
}

Box gridBox(const Dims& d) { return {glm::dvec3(-0.5), glm::dvec3(d.x - 0.5, d.y - 0.5, d.z - 0.5)}; }

VolumeView VolumeView::of(const Volume& v) {
  VolumeView view;
  view.type = v.type();
  view.dims = v.dims();
  std::visit([&view](const auto& s) { view.data = s.data(); }, v.storage());
  return view;
}

namespace {
template <class T>
RayResult castTyped(const T* data, const Dims& dims, const IndexRay& ray, SampleRange range,
                    const Classifier& classifier, const RenderSettings& settings) {
  RayResult out;
  Rgba acc;
  const float maxA = settings.maxOpacity;
  const Interpolation interp = settings.interpolation;
  for (int k = range.k0; k <= range.k1; ++k) {
    const CellPosition c = locate(dims, ray.position(k));
    const float f = sampleAt(data, dims, c, interp);
    ++out.samples;
    if (compositeSample(acc, classifier.classify(f), maxA)) break;
  }
  out.color = acc;
  return out;
}
}  // namespace

RayResult castRay(const VolumeView& v, const IndexRay& ray, SampleRange range, const Classifier& classifier,
                  const RenderSettings& settings) {
  if (range.empty()) return {};
  switch (v.type) {
    case VoxelType::UInt8:
      return castTyped(static_cast<const std::uint8_t*>(v.data), v.dims, ray, range, classifier, settings);
    case VoxelType::UInt16:
      return castTyped(static_cast<const std::uint16_t*>(v.data), v.dims, ray, range, classifier, settings);
    case VoxelType::Float32:
      return castTyped(static_cast<const float*>(v.data), v.dims, ray, range, classifier, settings);
  }
  return {};
}

}  // namespace tvcast

#include "brick_grid.h"
#include "cell_activity.h"

namespace tvcast {

namespace {
template <class T>
RayPrediction predictTyped(const T* data, const Dims& dims, const IndexRay& ray, SampleRange range,
                           const Classifier& classifier, const RenderSettings& settings, const CellActivity& act,
                           int frame, const RayResume& from, const BrickGrid* bricks) {
  RayPrediction out;
  Rgba acc = from.acc;
  const float maxA = settings.maxOpacity;
  const Interpolation interp = settings.interpolation;
  int firstActive = INT_MAX, lastActive = -1, stop = range.k1;
  // The first sample whose next relevant change is the earliest so far, and the minimum before it.
  int best = act.frames, bestK = range.k1 + 1, minBeforeBest = act.frames;
  Rgba accBeforeBest;
  for (int k = from.k; k <= range.k1; ++k) {
    const CellPosition c = locate(dims, ray.position(k));
    if (bricks) {
      const int skip = bricks->skipFrom(ray, c, k, frame);
      if (skip >= 0) {
        k = skip - 1;
        continue;
      }
    }
    const std::size_t cell = cellIndex(act.cells, c);
    if (!act.everActive(cell)) continue;  // exactly zero at every frame
    const CellActivity::State cs = act.state[cell];  // cursor at `frame`
    if (!CellActivity::activeFrom(cs, frame)) continue;  // zero now and at every later frame
    if (cs.next < best) {
      minBeforeBest = best;
      best = cs.next;
      bestK = k;
      accBeforeBest = acc;
    }
    if (CellActivity::activeFrom(cs, frame + 1)) {
      if (firstActive == INT_MAX) firstActive = k;
      lastActive = k;
    }
    const float f = sampleAt(data, dims, c, interp);
    ++out.samples;
    if (compositeSample(acc, classifier.classify(f), maxA)) {
      stop = k;
      break;
    }
  }
  out.color = acc;
  out.next = std::min(from.prefixNext, best);
  const bool resumed = from.k > range.k0;
  // SL3: a resumed cast did not visit the samples before from.k; they stay in the interval.
  out.refined.k0 = resumed ? range.k0 : firstActive == INT_MAX ? stop + 1 : firstActive;
  out.refined.k1 = stop < range.k1 ? range.k1 : resumed ? std::max(lastActive, from.k - 1) : lastActive;
  // Resume where the next change is when it is among the samples visited; when it is among the
  // samples before from.k (or there is none), the next cast starts over.
  out.restart = !(best < from.prefixNext);
  if (!out.restart) out.resume = {bestK, accBeforeBest, std::min(from.prefixNext, minBeforeBest)};
  return out;
}
}  // namespace

RayPrediction castRayPredict(const VolumeView& v, const IndexRay& ray, SampleRange range, const Classifier& classifier,
                             const RenderSettings& settings, const CellActivity& act, int frame,
                             const RayResume& from, const BrickGrid* bricks) {
  switch (v.type) {
    case VoxelType::UInt8:
      return predictTyped(static_cast<const std::uint8_t*>(v.data), v.dims, ray, range, classifier, settings, act,
                          frame, from, bricks);
    case VoxelType::UInt16:
      return predictTyped(static_cast<const std::uint16_t*>(v.data), v.dims, ray, range, classifier, settings, act,
                          frame, from, bricks);
    case VoxelType::Float32:
      return predictTyped(static_cast<const float*>(v.data), v.dims, ray, range, classifier, settings, act, frame, from, bricks);
  }
  return {};
}

}  // namespace tvcast
