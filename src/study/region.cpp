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

Region Region::labels(const Volume& atlas, const std::vector<int>& inside, bool smooth) {
  std::vector<std::uint8_t> byLabel;
  for (int l : inside) {
    if (l < 0 || l > 65535) throw std::invalid_argument("labels: a label must be in [0, 65535]");
    if (std::size_t(l) >= byLabel.size()) byLabel.resize(std::size_t(l) + 1, 0);
    byLabel[std::size_t(l)] = 1;
  }
  const Dims d = atlas.dims();
  std::vector<std::uint8_t> mask(d.count(), 0);
  for (int k = 0; k < d.z; ++k)
    for (int j = 0; j < d.y; ++j)
      for (int i = 0; i < d.x; ++i) {
        const double label = std::round(atlas.get(i, j, k));
        mask[d.linear(i, j, k)] = label >= 0 && label < double(byLabel.size()) && byLabel[std::size_t(label)] != 0;
      }
  Region r;
  r.kind = Kind::Labels;
  r.atlasIndexFromWorld = atlas.indexFromWorld();
  r.mask = std::make_shared<const LabelMask>(d, std::move(mask));
  r.smooth = smooth;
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
      const glm::dvec3 a(atlasIndexFromWorld * glm::dvec4(p, 1.0));  // atlas index space
      return smooth ? mask->smoothValue(a) >= 0.5 : mask->nearestInside(a);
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

namespace {

// Appends the nodes of `r` in a grid's index space (linear part L, worldFromIndex W) to `out`;
// returns the node's index. Parents come before their children.
int appendNodes(const Region& r, const glm::dmat4& W, const glm::dmat4& indexFromWorld, std::vector<SampleRegion::Node>& out) {
  const glm::dmat3 L(W);
  const int at = int(out.size());
  out.emplace_back();
  SampleRegion::Node n;
  switch (r.kind) {
    case Region::Kind::Plane:
      n.kind = SampleRegion::Kind::Plane;
      n.origin = glm::dvec3(indexFromWorld * glm::dvec4(r.point, 1.0));
      n.normal = glm::transpose(L) * r.normal;  // dot(L (p - o), n) = dot(p - o, L^T n)
      break;
    case Region::Kind::Box:
      n.kind = SampleRegion::Kind::Box;
      n.origin = glm::dvec3(indexFromWorld * glm::dvec4(r.center, 1.0));
      n.toBox = glm::transpose(r.axes) * L;
      n.halfSize = r.halfSize;
      break;
    case Region::Kind::Labels:
      n.kind = r.smooth ? SampleRegion::Kind::SmoothLabels : SampleRegion::Kind::Labels;
      n.atlasFromIndex = r.atlasIndexFromWorld * W;
      n.mask = r.mask;
      break;
    case Region::Kind::Intersection: n.kind = SampleRegion::Kind::Intersection; break;
    case Region::Kind::Union: n.kind = SampleRegion::Kind::Union; break;
    case Region::Kind::Complement: n.kind = SampleRegion::Kind::Complement; break;
  }
  for (const Region& c : r.children) n.children.push_back(appendNodes(c, W, indexFromWorld, out));
  out[std::size_t(at)] = std::move(n);
  return at;
}

}  // namespace

std::shared_ptr<const SampleRegion> Region::inIndexSpace(const glm::dmat4& worldFromIndex) const {
  std::vector<SampleRegion::Node> nodes;
  appendNodes(*this, worldFromIndex, glm::inverse(worldFromIndex), nodes);
  return std::make_shared<const SampleRegion>(std::move(nodes));
}

}  // namespace tvcast
