#include "output/image_error.h"

#include <algorithm>
#include <cmath>
#include <stdexcept>

namespace tvcast {

RgbImage RgbImage::over(const Image& im, const glm::dvec3& bg) {
  RgbImage out{im.width, im.height, std::vector<glm::vec3>(im.pixels.size())};
  const glm::vec3 b(bg);
  for (std::size_t p = 0; p < im.pixels.size(); ++p) {
    const Rgba& c = im.pixels[p];
    out.pixels[p] = glm::clamp(glm::vec3(c.r, c.g, c.b) + (1.0f - c.a) * b, 0.0f, 1.0f);
  }
  return out;
}

ImageError ImageError::between(const RgbImage& ref, const RgbImage& im) {
  if (ref.width != im.width || ref.height != im.height) throw std::invalid_argument("ImageError: sizes differ");
  ImageError e;
  double sq = 0;
  for (std::size_t p = 0; p < ref.pixels.size(); ++p)
    for (int c = 0; c < 3; ++c) {
      const double d = double(ref.pixels[p][c]) - double(im.pixels[p][c]);
      sq += d * d;
      e.maxAbs = std::max(e.maxAbs, std::abs(d));
    }
  const double mse = sq / (3.0 * double(std::max<std::size_t>(ref.pixels.size(), 1)));
  // Energy of the error's 8x8 block means, each counted for its pixels (whole blocks only).
  double blockEnergy = 0, wholeEnergy = 0;
  for (int y0 = 0; y0 + 8 <= ref.height; y0 += 8)
    for (int x0 = 0; x0 + 8 <= ref.width; x0 += 8)
      for (int c = 0; c < 3; ++c) {
        double mean = 0;
        for (int y = y0; y < y0 + 8; ++y)
          for (int x = x0; x < x0 + 8; ++x) {
            const std::size_t p = std::size_t(y) * std::size_t(ref.width) + std::size_t(x);
            const double d = double(ref.pixels[p][c]) - double(im.pixels[p][c]);
            mean += d / 64.0;
            wholeEnergy += d * d;
          }
        blockEnergy += 64.0 * mean * mean;
      }
  e.structured = wholeEnergy > 0 ? std::min(1.0, blockEnergy / wholeEnergy) : 0.0;
  e.psnr_dB = mse > 0 ? std::min(kPerfect, 10.0 * std::log10(1.0 / mse)) : kPerfect;
  // SSIM on luminance (Wang et al. 2004), 8x8 windows with stride 4, uniform weights.
  auto luma = [](const glm::vec3& c) { return 0.2126 * c.x + 0.7152 * c.y + 0.0722 * c.z; };
  const double c1 = 0.01 * 0.01, c2 = 0.03 * 0.03;
  const int win = std::min({8, ref.width, ref.height});
  double sum = 0;
  int windows = 0;
  for (int y0 = 0; y0 + win <= ref.height; y0 += 4)
    for (int x0 = 0; x0 + win <= ref.width; x0 += 4) {
      double mx = 0, my = 0, xx = 0, yy = 0, xy = 0;
      for (int y = y0; y < y0 + win; ++y)
        for (int x = x0; x < x0 + win; ++x) {
          const std::size_t p = std::size_t(y) * std::size_t(ref.width) + std::size_t(x);
          const double a = luma(ref.pixels[p]), b = luma(im.pixels[p]);
          mx += a, my += b, xx += a * a, yy += b * b, xy += a * b;
        }
      const double n = double(win * win);
      mx /= n, my /= n;
      const double vx = xx / n - mx * mx, vy = yy / n - my * my, cxy = xy / n - mx * my;
      sum += ((2 * mx * my + c1) * (2 * cxy + c2)) / ((mx * mx + my * my + c1) * (vx + vy + c2));
      ++windows;
    }
  e.ssim = windows ? sum / windows : 1.0;
  return e;
}

}  // namespace tvcast
