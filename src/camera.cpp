#include "camera.h"

#include <cmath>

namespace tvcast {

Ray Camera::ray(int px, int py) const {
  const glm::dvec3 forward = glm::normalize(center - eye);
  const glm::dvec3 right = glm::normalize(glm::cross(forward, up));
  const glm::dvec3 trueUp = glm::cross(right, forward);
  const double aspect = double(width) / double(height);
  // Image-plane coordinates in [-1, 1] (y up).
  const double sx = (2.0 * (px + 0.5) / width - 1.0);
  const double sy = 1.0 - 2.0 * (py + 0.5) / height;
  Ray r;
  if (projection == Projection::Perspective) {
    const double h = std::tan(glm::radians(fovY_deg) * 0.5);
    r.origin = eye;
    r.direction = glm::normalize(forward + right * (sx * h * aspect) + trueUp * (sy * h));
  } else {
    const double hh = orthoHeight_mm * 0.5;
    r.origin = eye + right * (sx * hh * aspect) + trueUp * (sy * hh);
    r.direction = forward;
  }
  return r;
}

}  // namespace tvcast
