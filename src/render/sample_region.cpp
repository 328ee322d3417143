#include "render/sample_region.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>
#include <string>

#include "core/parallel.h"

namespace tvcast {

LabelMask::LabelMask(const Dims& dims, std::vector<std::uint8_t> inside) : dims_(dims), inside_(std::move(inside)) {
  if (inside_.size() != dims.count()) throw std::invalid_argument("label mask: the mask does not match the atlas grid");
  if (dims.count() >= (std::size_t(1) << 32)) throw std::invalid_argument("label mask: the atlas has 2^32 voxels or more");
  sums_.build(dims, 1, [&](int i, int j, int k) { return inside_[dims.linear(i, j, k)] != 0; });
}

double LabelMask::at(int i, int j, int k) const {
  if (i < 0 || j < 0 || k < 0 || i >= dims_.x || j >= dims_.y || k >= dims_.z) return 0.0;
  return inside_[dims_.linear(i, j, k)] ? 1.0 : 0.0;
}

bool LabelMask::nearestInside(const glm::dvec3& a) const {
  const double i = std::round(a.x), j = std::round(a.y), k = std::round(a.z);
  if (!(i >= 0 && j >= 0 && k >= 0 && i < dims_.x && j < dims_.y && k < dims_.z)) return false;
  return inside_[dims_.linear(int(i), int(j), int(k))] != 0;
}

double LabelMask::smoothValue(const glm::dvec3& a) const {
  if (!(a.x > -1.0 && a.y > -1.0 && a.z > -1.0 && a.x < dims_.x && a.y < dims_.y && a.z < dims_.z)) return 0.0;
  const double fx = std::floor(a.x), fy = std::floor(a.y), fz = std::floor(a.z);
  const int i = int(fx), j = int(fy), k = int(fz);
  const double wx = a.x - fx, wy = a.y - fy, wz = a.z - fz;
  auto lerp = [](double u, double v, double w) { return u + w * (v - u); };
  const double y0 = lerp(lerp(at(i, j, k), at(i + 1, j, k), wx), lerp(at(i, j + 1, k), at(i + 1, j + 1, k), wx), wy);
  const double y1 = lerp(lerp(at(i, j, k + 1), at(i + 1, j, k + 1), wx),
                         lerp(at(i, j + 1, k + 1), at(i + 1, j + 1, k + 1), wx), wy);
  return lerp(y0, y1, wz);
}

std::uint64_t LabelMask::countIn(const glm::ivec3& lo, const glm::ivec3& hi) const {
  const int a[3] = {std::max(lo.x, 0), std::max(lo.y, 0), std::max(lo.z, 0)};
  const int b[3] = {std::min(hi.x, dims_.x - 1), std::min(hi.y, dims_.y - 1), std::min(hi.z, dims_.z - 1)};
  if (a[0] > b[0] || a[1] > b[1] || a[2] > b[2]) return 0;
  return sums_.count(a, b);
}

SampleRegion::SampleRegion(std::vector<Node> nodes) : nodes_(std::move(nodes)) {
  if (nodes_.empty()) throw std::invalid_argument("sample region: no node");
  for (std::size_t n = 0; n < nodes_.size(); ++n) {
    const Node& node = nodes_[n];
    const bool combination = node.kind == Kind::Intersection || node.kind == Kind::Union || node.kind == Kind::Complement;
    if (combination != !node.children.empty() || (node.kind == Kind::Complement && node.children.size() != 1))
      throw std::invalid_argument("sample region: node " + std::to_string(n) + " has the wrong number of children");
    if ((node.kind == Kind::Labels || node.kind == Kind::SmoothLabels) && !node.mask)
      throw std::invalid_argument("sample region: node " + std::to_string(n) + " has no label mask");
    for (const int c : node.children)
      if (c <= int(n) || std::size_t(c) >= nodes_.size())
        throw std::invalid_argument("sample region: node " + std::to_string(n) + " has a child out of order");
  }
}

bool SampleRegion::contains(int node, const glm::dvec3& p) const {
  const Node& n = nodes_[std::size_t(node)];
  switch (n.kind) {
    case Kind::Plane: return glm::dot(p - n.origin, n.normal) >= 0.0;
    case Kind::Box: {
      const glm::dvec3 q = n.toBox * (p - n.origin);
      return std::abs(q.x) <= n.halfSize.x && std::abs(q.y) <= n.halfSize.y && std::abs(q.z) <= n.halfSize.z;
    }
    case Kind::Labels: return n.mask->nearestInside(glm::dvec3(n.atlasFromIndex * glm::dvec4(p, 1.0)));
    case Kind::SmoothLabels: return n.mask->smoothValue(glm::dvec3(n.atlasFromIndex * glm::dvec4(p, 1.0))) >= 0.5;
    case Kind::Intersection:
      for (const int c : n.children)
        if (!contains(c, p)) return false;
      return true;
    case Kind::Union:
      for (const int c : n.children)
        if (contains(c, p)) return true;
      return false;
    case Kind::Complement: return !contains(n.children[0], p);
  }
  return false;
}

namespace {

// The range of a linear function a . (x - o) over the box [lo, hi].
void linearRange(const glm::dvec3& a, const glm::dvec3& o, const glm::dvec3& lo, const glm::dvec3& hi, double& min,
                 double& max) {
  min = max = 0.0;
  for (int c = 0; c < 3; ++c) {
    const double u = a[c] * (lo[c] - o[c]), v = a[c] * (hi[c] - o[c]);
    min += std::min(u, v);
    max += std::max(u, v);
  }
}

std::uint8_t stateOf(bool none, bool all) { return none ? kCellOutside : all ? kCellInside : kCellPartial; }

// An atlas index bound as an int, kept within one voxel of the grid (so huge or non-finite bounds
// cannot overflow).
int atlasBound(double v, int n) {
  if (!(v > -2.0)) return -2;
  if (!(v < double(n) + 1.0)) return n + 1;
  return int(std::floor(v));
}

}  // namespace

std::uint8_t SampleRegion::classify(int node, const glm::dvec3& lo, const glm::dvec3& hi) const {
  const Node& n = nodes_[std::size_t(node)];
  switch (n.kind) {
    case Kind::Plane: {
      double min, max;
      linearRange(n.normal, n.origin, lo, hi, min, max);
      return stateOf(max < 0.0, min >= 0.0);
    }
    case Kind::Box: {
      bool all = true;
      for (int r = 0; r < 3; ++r) {
        double min, max;
        linearRange(glm::dvec3(n.toBox[0][r], n.toBox[1][r], n.toBox[2][r]), n.origin, lo, hi, min, max);
        if (max < -n.halfSize[r] || min > n.halfSize[r]) return kCellOutside;
        all = all && min >= -n.halfSize[r] && max <= n.halfSize[r];
      }
      return all ? kCellInside : kCellPartial;
    }
    case Kind::Labels:
    case Kind::SmoothLabels: {
      // The atlas voxels any point of the box may read: the nearest ones of its atlas-space
      // bounds, or those a trilinear lookup reads; with a margin for rounding.
      glm::dvec3 alo(std::numeric_limits<double>::infinity()), ahi(-std::numeric_limits<double>::infinity());
      for (int c = 0; c < 8; ++c) {
        const glm::dvec3 p((c & 1) ? hi.x : lo.x, (c & 2) ? hi.y : lo.y, (c & 4) ? hi.z : lo.z);
        const glm::dvec3 a(n.atlasFromIndex * glm::dvec4(p, 1.0));
        alo = glm::min(alo, a);
        ahi = glm::max(ahi, a);
      }
      constexpr double eps = 1e-6;
      const bool smooth = n.kind == Kind::SmoothLabels;
      const double below = smooth ? -eps : 0.5 - eps, above = smooth ? eps : 0.5 + eps;
      const Dims& d = n.mask->dims();
      const glm::ivec3 a0(atlasBound(alo.x + below, d.x), atlasBound(alo.y + below, d.y), atlasBound(alo.z + below, d.z));
      glm::ivec3 a1(atlasBound(ahi.x + above, d.x), atlasBound(ahi.y + above, d.y), atlasBound(ahi.z + above, d.z));
      if (smooth) a1 += glm::ivec3(1);
      const std::uint64_t in = n.mask->countIn(a0, a1);
      const std::uint64_t all = std::uint64_t(a1.x - a0.x + 1) * std::uint64_t(a1.y - a0.y + 1) * std::uint64_t(a1.z - a0.z + 1);
      return stateOf(in == 0, in == all);
    }
    case Kind::Intersection: {
      bool all = true;
      for (const int c : n.children) {
        const std::uint8_t s = classify(c, lo, hi);
        if (s == kCellOutside) return kCellOutside;
        all = all && s == kCellInside;
      }
      return all ? kCellInside : kCellPartial;
    }
    case Kind::Union: {
      bool none = true;
      for (const int c : n.children) {
        const std::uint8_t s = classify(c, lo, hi);
        if (s == kCellInside) return kCellInside;
        none = none && s == kCellOutside;
      }
      return none ? kCellOutside : kCellPartial;
    }
    case Kind::Complement: {
      const std::uint8_t s = classify(n.children[0], lo, hi);
      return s == kCellInside ? kCellOutside : s == kCellOutside ? kCellInside : kCellPartial;
    }
  }
  return kCellPartial;
}

CellGrid SampleRegion::cells(const Dims& voxels, int threads) const {
  CellGrid g(voxels);
  // Index-space extent of cell c of an axis of n voxels, widened by a margin (index units) that
  // covers the rounding of a sample's position.
  constexpr double margin = 1e-3;
  auto extent = [&](int c, int cells, int n, double& lo, double& hi) {
    lo = (c == 0 ? -0.5 : double(c)) - margin;
    hi = (c == cells - 1 ? double(n) - 0.5 : double(c + 1)) + margin;
  };
  forEachIndex(g.cells.z, threads, [&](int k) {
    glm::dvec3 lo, hi;
    extent(k, g.cells.z, voxels.z, lo.z, hi.z);
    for (int j = 0; j < g.cells.y; ++j) {
      extent(j, g.cells.y, voxels.y, lo.y, hi.y);
      for (int i = 0; i < g.cells.x; ++i) {
        extent(i, g.cells.x, voxels.x, lo.x, hi.x);
        g.flag[g.cells.linear(i, j, k)] = classify(0, lo, hi);
      }
    }
  });
  return g;
}

}  // namespace tvcast
