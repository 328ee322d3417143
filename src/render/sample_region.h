#pragma once
#include <glm/glm.hpp>

#include <cstdint>
#include <memory>
#include <vector>

#include "core/dims.h"
#include "core/summed_volume.h"
#include "trl/cell_grid.h"

namespace tvcast {

// The voxels of an atlas whose label is one of a region's, with a summed-volume table so that
// the voxels inside any box of the atlas grid are counted in 8 lookups.
class LabelMask {
 public:
  // `inside`: per atlas voxel (x fastest), 1 when its label is the region's. Throws
  // std::invalid_argument when the sizes do not match or the grid has 2^32 voxels or more.
  LabelMask(const Dims& dims, std::vector<std::uint8_t> inside);

  const Dims& dims() const { return dims_; }
  // Atlas index space (voxel centres at integers). Outside the grid nothing is inside.
  bool nearestInside(const glm::dvec3& a) const;  // the voxel nearest a (std::round on each axis)
  double smoothValue(const glm::dvec3& a) const;  // the mask's trilinear value at a, 0 outside the grid
  // Voxels inside among the atlas voxels lo..hi (inclusive; any part outside the grid counts none).
  std::uint64_t countIn(const glm::ivec3& lo, const glm::ivec3& hi) const;

 private:
  double at(int i, int j, int k) const;
  Dims dims_;
  std::vector<std::uint8_t> inside_;
  SummedVolume sums_;  // of the voxels inside
};

// A study's region (study/region.h) in one modality's index space, as every caster tests it
// (docs/exactness.md §10): at each sample's position, and per cell of the modality's grid whether
// the region holds none, some or all of the cell's points (conservatively).
class SampleRegion {
 public:
  enum class Kind : std::uint8_t { Plane, Box, Labels, SmoothLabels, Intersection, Union, Complement };
  struct Node {
    Kind kind = Kind::Plane;
    glm::dvec3 origin{0.0};     // index space: the plane's point, the box's centre
    glm::dvec3 normal{0.0};     // plane: keeps p with dot(p - origin, normal) >= 0 (index space)
    glm::dmat3 toBox{1.0};      // box: index-space offsets from `origin` to the box's axes (mm)
    glm::dvec3 halfSize{0.0};   // box: mm along its axes
    glm::dmat4 atlasFromIndex{1.0};
    std::shared_ptr<const LabelMask> mask;
    std::vector<int> children;  // intersection, union (any number), complement (one): node indices
  };
  // Node 0 is the root; a node's children come after it. Throws std::invalid_argument when a
  // node's children do not fit its kind.
  explicit SampleRegion(std::vector<Node> nodes);

  // Whether the point (index space) is inside.
  bool contains(const glm::vec3& p) const { return contains(0, glm::dvec3(p)); }
  // Per cell of a grid of `voxels`: kCellOutside when the region holds none of the cell's points,
  // kCellInside when it holds all, else kCellPartial (and when unsure). A cell's points are those
  // its samples may take: [i, i+1] on each axis, out to the grid's face (-0.5 or n - 0.5) at the
  // edge cells. `threads` as forEachIndex; the result does not depend on it.
  CellGrid cells(const Dims& voxels, int threads = 0) const;

 private:
  bool contains(int node, const glm::dvec3& p) const;
  std::uint8_t classify(int node, const glm::dvec3& lo, const glm::dvec3& hi) const;
  std::vector<Node> nodes_;
};

}  // namespace tvcast
