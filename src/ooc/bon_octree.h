#pragma once
#include <glm/glm.hpp>

#include <cstddef>
#include <functional>
#include <string>
#include <vector>

namespace tvcast {

// A leaf of a branch-on-need octree over a grid's interpolation cells: cells lo..hi-1 per axis
// (index space of the full grid, 0 <= lo < hi <= cells). Its path names it: one digit per level,
// bit 0 set on the high side of the node's x split, bit 1 of y, bit 2 of z ("r" is the root).
struct OctreeLeaf {
  std::string path;
  glm::ivec3 lo{0}, hi{0};
};

// Node split rule, one axis: a node of more than `grain` cells splits at a multiple of the grain
// near its middle; -1 when it does not split.
int octreeSplit(int lo, int hi, int grain);

// The BON octree of a grid of `cells`: a node is split while cost(lo, hi) (its bytes when stored)
// exceeds `budget`, or `alsoSplit(lo, hi)` says so, and some axis is longer than `grain`; only the
// leaves are returned, in path order.
using OctreeBoxTest = std::function<bool(const glm::ivec3&, const glm::ivec3&)>;
std::vector<OctreeLeaf> buildBonOctree(const glm::ivec3& cells, int grain, double budget,
                                       const std::function<double(const glm::ivec3&, const glm::ivec3&)>& cost,
                                       const OctreeBoxTest& alsoSplit = nullptr);

// The leaves' front-to-back order for every ray of a view (indices into `leaves`): at every node
// the children on the side of the ray's start come first. For a perspective view `eye` is the eye
// in the grid's index space (as the caster's float ray origin); for an orthographic view `dir` is
// the rays' index-space direction. A ray meets the leaves in this order along its samples.
std::vector<std::size_t> frontToBack(const std::vector<OctreeLeaf>& leaves, const glm::ivec3& cells, int grain,
                                     bool perspective, const glm::vec3& eye, const glm::vec3& dir);

}  // namespace tvcast
