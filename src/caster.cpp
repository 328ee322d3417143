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
                           int frame, const BrickGrid* bricks) {
  RayPrediction out;
  Rgba acc;
  const float maxA = settings.maxOpacity;
  const Interpolation interp = settings.interpolation;
  int next = act.frames, firstActive = INT_MAX, lastActive = -1, stop = range.k1;
  for (int k = range.k0; k <= range.k1; ++k) {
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
    if (cs.next < next) next = cs.next;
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
  out.next = next;
  out.refined.k0 = firstActive == INT_MAX ? stop + 1 : firstActive;
  out.refined.k1 = stop < range.k1 ? range.k1 : lastActive;
  return out;
}
}  // namespace

RayPrediction castRayPredict(const VolumeView& v, const IndexRay& ray, SampleRange range, const Classifier& classifier,
                             const RenderSettings& settings, const CellActivity& act, int frame,
                             const BrickGrid* bricks) {
  if (range.empty()) {
    RayPrediction p;
    p.next = act.frames;
    p.refined = range;
    return p;
  }
  switch (v.type) {
    case VoxelType::UInt8:
      return predictTyped(static_cast<const std::uint8_t*>(v.data), v.dims, ray, range, classifier, settings, act,
                          frame, bricks);
    case VoxelType::UInt16:
      return predictTyped(static_cast<const std::uint16_t*>(v.data), v.dims, ray, range, classifier, settings, act,
                          frame, bricks);
    case VoxelType::Float32:
      return predictTyped(static_cast<const float*>(v.data), v.dims, ray, range, classifier, settings, act, frame, bricks);
  }
  return {};
}

}  // namespace tvcast
