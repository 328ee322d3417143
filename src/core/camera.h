#pragma once
#include <glm/glm.hpp>

#include "core/ray.h"

namespace tvcast {

enum class Projection { Perspective, Orthographic };

// A look-at camera in world space (mm). Pixel (0, 0) is the top-left of the image.
struct Camera {
  glm::dvec3 eye{0.0, -400.0, 0.0};
  glm::dvec3 center{0.0};
  glm::dvec3 up{0.0, 0.0, 1.0};
  Projection projection = Projection::Perspective;
  double fovY_deg = 30.0;       // perspective: full vertical field of view
  double orthoHeight_mm = 200;  // orthographic: height of the view
  int width = 800, height = 800;  // the pixels rendered: the image, or a tile of it
  // A tile of a larger image (sort-first decomposition): this camera renders the pixels
  // [tileX, tileX + width) x [tileY, tileY + height) of a fullWidth x fullHeight image, each pixel's
  // ray and sample lattice those of the whole image's pixel. fullWidth 0: the whole image.
  int tileX = 0, tileY = 0, fullWidth = 0, fullHeight = 0;
  int imageWidth() const { return fullWidth > 0 ? fullWidth : width; }
  int imageHeight() const { return fullWidth > 0 ? fullHeight : height; }
  // The tile [x0, x0 + w) x [y0, y0 + h) of this camera's whole image.
  Camera tile(int x0, int y0, int w, int h) const {
    Camera c = *this;
    c.fullWidth = imageWidth();
    c.fullHeight = imageHeight();
    c.tileX = x0, c.tileY = y0, c.width = w, c.height = h;
    return c;
  }

  // The view's orthonormal frame and image-plane scale, computed once per view.
  struct Basis {
    glm::dvec3 forward, right, up;
    double halfWidth, halfHeight;  // perspective: tan-scaled; orthographic: mm
  };
  Basis basis() const;

  // The ray through the centre of pixel (px, py) of the tile, 0 <= px < width, 0 <= py < height.
  // Perspective rays start at the eye; orthographic rays start on the plane through the eye.
  Ray ray(int px, int py, const Basis& b) const;
  Ray ray(int px, int py) const { return ray(px, py, basis()); }
};

}  // namespace tvcast
