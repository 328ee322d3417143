#pragma once
#include <glm/glm.hpp>

#include <cstdint>
#include <memory>
#include <vector>

#include "core/sequence.h"
#include "core/volume.h"
#include "trl/cell_grid.h"

namespace tvcast {

// A region of world space (mm) that clips chosen modalities: clip planes, oriented boxes and label
// masks of an atlas, combined by intersection, union and complement. A region is applied voxel by
// voxel: a voxel is inside when its centre is; a sample is inside when all 8 voxels of its
// interpolation cell are, so no voxel outside the region ever reaches a sample.
struct Region {
  enum class Kind { Plane, Box, Labels, Intersection, Union, Complement };
  Kind kind = Kind::Plane;
  // Plane: keeps the points p with dot(p - point, normal) >= 0 (world mm).
  glm::dvec3 point{0.0}, normal{1.0, 0.0, 0.0};
  // Box: centre (world mm), half sizes (mm) along its axes (orthonormal columns, world space).
  glm::dvec3 center{0.0}, halfSize{0.0};
  glm::dmat3 axes{1.0};
  // Labels: the atlas (labels at voxel centres, nearest voxel) and which labels are inside.
  std::shared_ptr<const Volume> atlas;
  glm::dmat4 atlasIndexFromWorld{1.0};
  std::vector<std::uint8_t> labelInside;  // by label value, 0 <= label < size
  // Intersection, union: any number of children; complement: one.
  std::vector<Region> children;

  static Region plane(const glm::dvec3& point, const glm::dvec3& normal);
  static Region box(const glm::dvec3& center, const glm::dvec3& size, const glm::dmat3& axes = glm::dmat3(1.0));
  static Region labels(std::shared_ptr<const Volume> atlas, const std::vector<int>& inside);
  static Region combine(Kind kind, std::vector<Region> children);

  bool contains(const glm::dvec3& world) const;
};

// Per voxel of a grid (index space, x fastest): 1 when the voxel's centre lies in the region.
std::vector<std::uint8_t> voxelsInside(const Region& region, const GridLayout& grid);

}  // namespace tvcast
