#include "render/view_rays.h"

namespace tvcast {

ViewRays::ViewRays(const Camera& cam, const glm::dmat4& indexFromWorld, const RenderSettings& settings)
    : camera(cam), step_mm(settings.step_mm), perspective_(cam.projection == Projection::Perspective),
      jitter_(settings.jitter) {
  const double step = settings.step_mm;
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
