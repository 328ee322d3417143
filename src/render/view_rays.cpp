#include "render/view_rays.h"

#include <algorithm>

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
  // Per pixel these would cost two divisions.
  sx_.resize(std::size_t(std::max(cam.width, 0)));
  sy_.resize(std::size_t(std::max(cam.height, 0)));
  for (int x = 0; x < cam.width; ++x) sx_[std::size_t(x)] = 2.0 * ((x + cam.tileX) + 0.5) / cam.imageWidth() - 1.0;
  for (int y = 0; y < cam.height; ++y) sy_[std::size_t(y)] = 1.0 - 2.0 * ((y + cam.tileY) + 0.5) / cam.imageHeight();
}

ViewRays::PixelRect ViewRays::footprint(const std::optional<Box>& box) const {
  if (!box || box->empty()) return {};
  const PixelRect all{0, 0, camera.width, camera.height};
  // Index-space offsets from the origin in the basis (forward, right, up): a point on pixel
  // (sx, sy)'s ray is a * (forward + sx right + sy up) (perspective, a > 0), or
  // a * forward + sx right + sy up (orthographic).
  const glm::dmat3 basis(indexForward_, indexRight_, indexUp_);
  if (std::abs(glm::determinant(basis)) < 1e-300) return all;
  const glm::dmat3 inverse = glm::inverse(basis);
  double lo[2] = {1e300, 1e300}, hi[2] = {-1e300, -1e300};
  for (int c = 0; c < 8; ++c) {
    const glm::dvec3 f = inverse * (box->corner(c) - origin_);
    double s[2] = {f.y, f.z};
    if (perspective_) {
      if (!(f.x > 1e-9)) return all;
      s[0] /= f.x, s[1] /= f.x;
    }
    for (int a = 0; a < 2; ++a) lo[a] = std::min(lo[a], s[a]), hi[a] = std::max(hi[a], s[a]);
  }
  // sx = 2 (x + 0.5) / width - 1, sy = 1 - 2 (y + 0.5) / height.
  // n: the whole image's pixels; offset and size: the tile's.
  auto pixels = [](double a, double b, int n, int offset, int size, bool flip, int& p0, int& p1) {
    double u0 = (a + 1.0) * 0.5 * n - 0.5, u1 = (b + 1.0) * 0.5 * n - 0.5;
    if (flip) u0 = (1.0 - b) * 0.5 * n - 0.5, u1 = (1.0 - a) * 0.5 * n - 0.5;
    p0 = int(std::clamp(std::floor(u0) - 1.0 - offset, 0.0, double(size)));
    p1 = int(std::clamp(std::ceil(u1) + 2.0 - offset, 0.0, double(size)));
  };
  PixelRect r;
  pixels(lo[0], hi[0], camera.imageWidth(), camera.tileX, camera.width, false, r.x0, r.x1);
  pixels(lo[1], hi[1], camera.imageHeight(), camera.tileY, camera.height, true, r.y0, r.y1);
  if (r.x0 >= r.x1 || r.y0 >= r.y1) return {};
  return r;
}

}  // namespace tvcast
