#include "ooc/bon_octree.h"

#include <algorithm>
#include <stdexcept>

namespace tvcast {

int octreeSplit(int lo, int hi, int grain) {
  if (hi - lo <= grain) return -1;
  const int half = (hi - lo) / 2;
  const int s = lo + (half + grain - 1) / grain * grain;
  return s < hi ? s : -1;
}

namespace {

void splitNode(const std::string& path, const glm::ivec3& lo, const glm::ivec3& hi, int grain, double budget,
               const std::function<double(const glm::ivec3&, const glm::ivec3&)>& cost, const OctreeBoxTest& alsoSplit,
               std::vector<OctreeLeaf>& out) {
  const glm::ivec3 s{octreeSplit(lo.x, hi.x, grain), octreeSplit(lo.y, hi.y, grain), octreeSplit(lo.z, hi.z, grain)};
  const bool splits = s.x >= 0 || s.y >= 0 || s.z >= 0;
  if (!splits || (cost(lo, hi) <= budget && !(alsoSplit && alsoSplit(lo, hi)))) {
    out.push_back({path, lo, hi});
    return;
  }
  for (int c = 0; c < 8; ++c) {
    glm::ivec3 clo = lo, chi = hi;
    bool exists = true;
    for (int a = 0; a < 3; ++a) {
      const bool high = (c >> a) & 1;
      if (s[a] < 0) {
        if (high) exists = false;
        continue;
      }
      if (high) clo[a] = s[a];
      else chi[a] = s[a];
    }
    if (exists) splitNode(path + char('0' + c), clo, chi, grain, budget, cost, alsoSplit, out);
  }
}

}  // namespace

std::vector<OctreeLeaf> buildBonOctree(const glm::ivec3& cells, int grain, double budget,
                                       const std::function<double(const glm::ivec3&, const glm::ivec3&)>& cost,
                                       const OctreeBoxTest& alsoSplit) {
  if (cells.x < 1 || cells.y < 1 || cells.z < 1 || grain < 1) throw std::invalid_argument("buildBonOctree: empty grid");
  std::vector<OctreeLeaf> out;
  splitNode("r", glm::ivec3(0), cells, grain, budget, cost, alsoSplit, out);
  return out;
}

std::vector<std::size_t> frontToBack(const std::vector<OctreeLeaf>& leaves, const glm::ivec3& cells, int grain,
                                     bool perspective, const glm::vec3& eye, const glm::vec3& dir) {
  std::vector<std::string> keys(leaves.size());
  for (std::size_t i = 0; i < leaves.size(); ++i) {
    const std::string& path = leaves[i].path;
    if (path.empty() || path[0] != 'r') throw std::invalid_argument("octree path '" + path + "' does not start at the root");
    glm::ivec3 lo(0), hi = cells;
    std::string key;
    for (std::size_t l = 1; l < path.size(); ++l) {
      const int digit = path[l] - '0';
      if (digit < 0 || digit > 7) throw std::invalid_argument("octree path '" + path + "' has a bad digit");
      int side = 0;
      for (int a = 0; a < 3; ++a) {
        const int s = octreeSplit(lo[a], hi[a], grain);
        if (s < 0) continue;
        // The ray's start is on the high side: it meets the high child first.
        const bool high = perspective ? eye[a] >= float(s) : dir[a] < 0.0f;
        if (high) side |= 1 << a;
        if ((digit >> a) & 1) lo[a] = s;
        else hi[a] = s;
      }
      key += char('0' + (digit ^ side));
    }
    keys[i] = key;
  }
  std::vector<std::size_t> order(leaves.size());
  for (std::size_t i = 0; i < order.size(); ++i) order[i] = i;
  std::sort(order.begin(), order.end(), [&](std::size_t a, std::size_t b) { return keys[a] < keys[b]; });
  return order;
}

}  // namespace tvcast
