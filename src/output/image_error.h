#pragma once
#include <glm/glm.hpp>

#include <vector>

#include "core/image.h"

namespace tvcast {

// An image composited over its background: RGB floats in [0, 1], row-major.
struct RgbImage {
  int width = 0, height = 0;
  std::vector<glm::vec3> pixels;
  static RgbImage over(const Image& image, const glm::dvec3& background);
};

// How far an image is from a reference of the same size (RGB in [0, 1]).
struct ImageError {
  double psnr_dB = 0;  // 10 log10(1 / MSE) over the RGB channels; kPerfect when equal
  double ssim = 1;     // mean SSIM of the luminance over 8x8 windows (stride 4)
  double maxAbs = 0;   // largest channel difference
  // Structured error: the share of the error's energy (RGB) left in its means over 8x8-pixel
  // blocks, in [0, 1]. Noise-like error averages out in a block (low); bands and rings wider
  // than a block keep their energy (high). 0 when the images are equal.
  double structured = 0;
  static constexpr double kPerfect = 100.0;
  static ImageError between(const RgbImage& reference, const RgbImage& image);
};

}  // namespace tvcast
