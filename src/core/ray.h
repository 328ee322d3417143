#pragma once
#include <glm/glm.hpp>

namespace tvcast {

// A ray in world space (mm): origin + t * direction, |direction| = 1, so t is in mm.
struct Ray {
  glm::dvec3 origin{0.0};
  glm::dvec3 direction{0.0, 0.0, 1.0};
  glm::dvec3 at(double t) const { return origin + t * direction; }
};

}  // namespace tvcast
