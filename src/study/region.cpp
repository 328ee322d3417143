#include "study/region.h"

#include <cmath>
#include <stdexcept>

namespace tvcast {

Region Region::plane(const glm::dvec3& point, const glm::dvec3& normal) {
  const double n = glm::length(normal);
  if (!(n > 0.0) || !std::isfinite(n)) throw std::invalid_argument("clip plane: the normal must be a non-zero vector");
  Region r;
  r.kind = Kind::Plane;
  r.point = point;
  r.normal = normal / n;
  return r;
}

Region Region::box(const glm::dvec3& center, const glm::dvec3& size, const glm::dmat3& axes) {
  if (!(size.x > 0 && size.y > 0 && size.z > 0)) throw std::invalid_argument("box: every size must be > 0 mm");
  Region r;
  r.kind = Kind::Box;
  r.center = center;
  r.halfSize = size * 0.5;
  for (int c = 0; c < 3; ++c) {
    const double n = glm::length(axes[c]);
    if (!(n > 0.0)) throw std::invalid_argument("box: the axes must be non-zero vectors");
    r.axes[c] = axes[c] / n;
  }
  return r;
}

Region Region::labels(std::shared_ptr<const Volume> atlas, const std::vector<int>& inside) {
  Region r;
  r.kind = Kind::Labels;
  r.atlasIndexFromWorld = atlas->indexFromWorld();
  r.atlas = std::move(atlas);
  for (int l : inside) {
    if (l < 0 || l > 65535) throw std::invalid_argument("labels: a label must be in [0, 65535]");
    if (std::size_t(l) >= r.labelInside.size()) r.labelInside.resize(std::size_t(l) + 1, 0);
    r.labelInside[std::size_t(l)] = 1;
  }
  return r;
}

Region Region::combine(Kind kind, std::vector<Region> children) {
  if (kind == Kind::Complement && children.size() != 1) throw std::invalid_argument("complement: exactly one region");
  if ((kind == Kind::Intersection || kind == Kind::Union) && children.empty())
    throw std::invalid_argument("intersection and union need at least one region");
  Region r;
  r.kind = kind;
  r.children = std::move(children);
  return r;
}

bool Region::contains(const glm::dvec3& p) const {
  switch (kind) {
    case Kind::Plane: return glm::dot(p - point, normal) >= 0.0;
    case Kind::Box: {
      const glm::dvec3 q = glm::transpose(axes) * (p - center);
      return std::abs(q.x) <= halfSize.x && std::abs(q.y) <= halfSize.y && std::abs(q.z) <= halfSize.z;
    }
    case Kind::Labels: {
      const glm::dvec3 x(atlasIndexFromWorld * glm::dvec4(p, 1.0));  // atlas index space
      const Dims d = atlas->dims();
      const double i = std::round(x.x), j = std::round(x.y), k = std::round(x.z);
      if (!(i >= 0 && j >= 0 && k >= 0 && i < d.x && j < d.y && k < d.z)) return false;
      const double label = std::round(atlas->get(int(i), int(j), int(k)));
      return label >= 0 && label < double(labelInside.size()) && labelInside[std::size_t(label)] != 0;
    }
    case Kind::Intersection:
      for (const auto& c : children)
        if (!c.contains(p)) return false;
      return true;
    case Kind::Union:
      for (const auto& c : children)
        if (c.contains(p)) return true;
      return false;
    case Kind::Complement: return !children[0].contains(p);
  }
  return false;
}

std::vector<std::uint8_t> voxelsInside(const Region& region, const GridLayout& g) {
  std::vector<std::uint8_t> out(g.dims.count());
  std::size_t v = 0;
  for (int k = 0; k < g.dims.z; ++k)
    for (int j = 0; j < g.dims.y; ++j)
      for (int i = 0; i < g.dims.x; ++i, ++v)
        out[v] = region.contains(glm::dvec3(g.worldFromIndex * glm::dvec4(i, j, k, 1.0))) ? 1 : 0;
  return out;
}

}  // namespace tvcast
