#pragma once
#include <vector>

#include "camera.h"
#include "caster.h"
#include "cell_activity.h"
#include "parallel.h"

namespace tvcast {

// Per-pixel work shared by the methods: the rays of a view in a modality's index space and their
// space-leaping intervals.
struct ViewRays {
  Camera camera;
  glm::dmat4 indexFromWorld{1.0};
  double step_mm = 1.0;
  Camera::Basis basis = camera.basis();

  IndexRay ray(int x, int y) const { return toIndexRay(camera.ray(x, y, basis), indexFromWorld, step_mm); }
  // SL1: the samples inside the sample box (nullopt: none).
  SampleRange sl1(const IndexRay& r, const std::optional<Box>& sampleBox) const {
    return sampleBox ? samplesInBox(r, *sampleBox) : SampleRange{};
  }
};

// SL2's per-view pre-pass: for every pixel, the samples of its SL1 range between the first and the
// last sample whose cell satisfies `relevant(cell)`.
template <class Relevant>
std::vector<SampleRange> sl2Intervals(const ViewRays& view, const std::optional<Box>& sampleBox, const Dims& voxels,
                                      const Dims& cells, const RenderSettings& settings, const Relevant& relevant) {
  const int w = view.camera.width, h = view.camera.height;
  std::vector<SampleRange> out(std::size_t(w) * std::size_t(h));
  forEachTile(w, h, settings.tileSize, settings.threads, [&](int x0, int y0, int x1, int y1) {
    for (int y = y0; y < y1; ++y)
      for (int x = x0; x < x1; ++x) {
        const IndexRay ray = view.ray(x, y);
        const SampleRange r = view.sl1(ray, sampleBox);
        SampleRange o;
        for (int k = r.k0; k <= r.k1; ++k)
          if (relevant(cellIndex(cells, locate(voxels, ray.position(k))))) {
            if (o.empty()) o.k0 = k;
            o.k1 = k;
          }
        out[std::size_t(y) * std::size_t(w) + std::size_t(x)] = o;
      }
  });
  return out;
}

}  // namespace tvcast
