#pragma once
#include <glm/glm.hpp>

#include <cstdint>
#include <memory>
#include <vector>

#include "core/volume.h"
#include "render/sample_region.h"

namespace tvcast {

// A region of world space (mm) that clips chosen modalities: clip planes, oriented boxes and label
// masks of an atlas, combined by intersection, union and complement. A region is tested at each
// sample's point (docs/exactness.md §10), in the modality's index space (inIndexSpace).
struct Region {
  enum class Kind { Plane, Box, Labels, Intersection, Union, Complement };
  Kind kind = Kind::Plane;
  // Plane: keeps the points p with dot(p - point, normal) >= 0 (world mm).
  glm::dvec3 point{0.0}, normal{1.0, 0.0, 0.0};
  // Box: centre (world mm), half sizes (mm) along its axes (orthonormal columns, world space).
  glm::dvec3 center{0.0}, halfSize{0.0};
  glm::dmat3 axes{1.0};
  // Labels: the atlas voxels whose label is the region's; a point is inside when its nearest
  // atlas voxel is, or with `smooth` when the mask's trilinear value there is >= 0.5.
  std::shared_ptr<const LabelMask> mask;
  glm::dmat4 atlasIndexFromWorld{1.0};
  bool smooth = false;
  // Intersection, union: any number of children; complement: one.
  std::vector<Region> children;

  static Region plane(const glm::dvec3& point, const glm::dvec3& normal);
  static Region box(const glm::dvec3& center, const glm::dvec3& size, const glm::dmat3& axes = glm::dmat3(1.0));
  // `inside`: the label values inside, 0 <= label <= 65535.
  static Region labels(const Volume& atlas, const std::vector<int>& inside, bool smooth = false);
  static Region combine(Kind kind, std::vector<Region> children);

  // Whether a world point (LPS mm) is inside.
  bool contains(const glm::dvec3& world) const;
  // The region in the index space of a grid with `worldFromIndex`, as casters test it.
  std::shared_ptr<const SampleRegion> inIndexSpace(const glm::dmat4& worldFromIndex) const;
};

}  // namespace tvcast
