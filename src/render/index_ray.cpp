#include "render/index_ray.h"

#include <climits>
#include <cmath>

namespace tvcast {

IndexRay toIndexRay(const Ray& ray, const glm::dmat4& indexFromWorld, double step_mm) {
  IndexRay r;
  r.o = glm::dvec3(indexFromWorld * glm::dvec4(ray.origin, 1.0));
  r.d = glm::dvec3(indexFromWorld * glm::dvec4(ray.direction * step_mm, 0.0));
  r.of = glm::vec3(r.o);
  r.df = glm::vec3(r.d);
  return r;
}

SampleRange samplesInBox(const IndexRay& ray, const Box& box) {
  const auto hit = intersect(box, ray.o, ray.d, 0.0);
  if (!hit) return {};
  const double lo = std::ceil(hit->t0), hi = std::floor(hit->t1);
  if (lo > hi || lo > double(INT_MAX)) return {};
  return {int(lo), hi > double(INT_MAX - 1) ? INT_MAX - 1 : int(hi)};
}

Box gridBox(const Dims& d) { return {glm::dvec3(-0.5), glm::dvec3(d.x - 0.5, d.y - 0.5, d.z - 0.5)}; }

}  // namespace tvcast
