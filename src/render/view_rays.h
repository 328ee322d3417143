#pragma once
#include <vector>

#include "core/camera.h"
#include "core/parallel.h"
#include "render/index_ray.h"
#include "render/render_settings.h"
#include "trl/cell_activity.h"

#include <cmath>

namespace tvcast {

// Per-pixel work shared by the methods: the rays of a view in a modality's index space and their
// space-leaping intervals. The camera's rays are affine in the image-plane coordinates, so each
// pixel's index-space ray comes from a few precomputed vectors: every method calls ray(x, y) and
// gets the same bits. With jitter, sample k of pixel (x, y) lies at t = (k + latticeOffset(x, y))
// * step from the eye (or the image plane): one lattice per pixel, the same for every method.
class ViewRays {
 public:
  // settings: the step (world mm) and whether the lattice is jittered per pixel.
  ViewRays(const Camera& camera, const glm::dmat4& indexFromWorld, const RenderSettings& settings);

  Camera camera;  // the view (a new view: a new ViewRays)
  double step_mm;

  // 0 <= x < camera.width, 0 <= y < camera.height.
  IndexRay ray(int x, int y) const { return ray(x, y, stepScale(x, y)); }
  // The same with the pixel's stepScale given: it depends on the camera alone, so one value serves
  // every modality's view of that camera (the same bits).
  IndexRay ray(int x, int y, double scale) const {
    const IndexRay r = unjitteredRay(x, y, scale);
    return jitter_ ? jittered(r, x + camera.tileX, y + camera.tileY) : r;
  }
  // Perspective: step_mm over the length of pixel (x, y)'s world direction (it makes that one step);
  // orthographic: 1 (unused).
  double stepScale(int x, int y) const {
    if (!perspective_) return 1.0;
    const glm::dvec3 world = worldForward_ + sx_[std::size_t(x)] * worldRight_ + sy_[std::size_t(y)] * worldUp_;
    return step_mm / std::sqrt(glm::dot(world, world));
  }
  // The pixel's ray from the eye (perspective) or the image plane, its sample k at t = k * step.
  IndexRay unjitteredRay(int x, int y) const { return unjitteredRay(x, y, stepScale(x, y)); }
  IndexRay unjitteredRay(int x, int y, double scale) const {
    const double sx = sx_[std::size_t(x)], sy = sy_[std::size_t(y)];
    IndexRay r;
    if (perspective_) {
      r.o = origin_;
      r.d = (indexForward_ + sx * indexRight_ + sy * indexUp_) * scale;
    } else {
      r.o = origin_ + sx * indexRight_ + sy * indexUp_;
      r.d = indexForward_;
    }
    r.of = glm::vec3(r.o);
    r.df = glm::vec3(r.d);
    return r;
  }
  // The pixels [x0, x1) x [y0, y1) outside which no ray meets `box` (index space): the box's
  // corners projected onto the image, with a pixel of margin; the whole image when a corner is
  // not in front of the eye (perspective). Empty when the box is.
  struct PixelRect {
    int x0 = 0, y0 = 0, x1 = 0, y1 = 0;
    bool contains(int x, int y) const { return x >= x0 && x < x1 && y >= y0 && y < y1; }
  };
  PixelRect footprint(const std::optional<Box>& box) const;
  // SL1: the samples inside the sample box (nullopt: none).
  SampleRange sl1(const IndexRay& r, const std::optional<Box>& sampleBox) const {
    return sampleBox ? samplesInBox(r, *sampleBox) : SampleRange{};
  }

 private:
  static IndexRay jittered(IndexRay r, int x, int y) {  // x, y: the whole image's pixel
    r.o += latticeOffset(x, y) * r.d;  // sample k at t = (k + offset) * step
    r.of = glm::vec3(r.o);
    return r;
  }
  bool perspective_, jitter_;
  // Image-plane coordinates in [-1, 1] of the columns 0 <= x < width and rows 0 <= y < height, of the
  // whole image's pixel (a tile's pixel x is the image's x + tileX: the same bits in a tile).
  std::vector<double> sx_, sy_;
  glm::dvec3 origin_;                                 // index space: the eye, or the image centre
  glm::dvec3 indexForward_, indexRight_, indexUp_;    // index space, per unit of sx, sy
  glm::dvec3 worldForward_, worldRight_, worldUp_;    // world space (perspective normalization)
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
