#include "core/camera.h"

#include <cmath>

namespace tvcast {

Camera::Basis Camera::basis() const {
  Basis b;
  b.forward = glm::normalize(center - eye);
  b.right = glm::normalize(glm::cross(b.forward, up));
  b.up = glm::cross(b.right, b.forward);
  const double aspect = double(imageWidth()) / double(imageHeight());
  const double h = projection == Projection::Perspective ? std::tan(glm::radians(fovY_deg) * 0.5) : orthoHeight_mm * 0.5;
  b.halfHeight = h;
  b.halfWidth = h * aspect;
  return b;
}

Ray Camera::ray(int px, int py, const Basis& b) const {
  // Image-plane coordinates in [-1, 1] (y up).
  const double sx = (2.0 * ((px + tileX) + 0.5) / imageWidth() - 1.0);
  const double sy = 1.0 - 2.0 * ((py + tileY) + 0.5) / imageHeight();
  Ray r;
  if (projection == Projection::Perspective) {
    r.origin = eye;
    r.direction = glm::normalize(b.forward + b.right * (sx * b.halfWidth) + b.up * (sy * b.halfHeight));
  } else {
    r.origin = eye + b.right * (sx * b.halfWidth) + b.up * (sy * b.halfHeight);
    r.direction = b.forward;
  }
  return r;
}

}  // namespace tvcast
