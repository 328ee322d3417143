#include "render/view_rays.h"

namespace tvcast {

ViewRays::ViewRays(const Camera& cam, const glm::dmat4& indexFromWorld, double step)
    : camera(cam), step_mm(step), perspective_(cam.projection == Projection::Perspective) {
  const Camera::Basis b = cam.basis();
  const glm::dmat3 m(indexFromWorld);
  worldForward_ = b.forward;
  worldRight_ = b.right * b.halfWidth;
  worldUp_ = b.up * b.halfHeight;
  origin_ = glm::dvec3(indexFromWorld * glm::dvec4(cam.eye, 1.0));
  indexRight_ = m * worldRight_;
  indexUp_ = m * worldUp_;
  indexForward_ = perspective_ ? m * worldForward_ : m * (worldForward_ * step);
}

}  // namespace tvcast
