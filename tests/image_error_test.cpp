#include <gtest/gtest.h>

#include "output/image_error.h"

using namespace tvcast;

TEST(ImageError, EqualImagesArePerfect) {
  Image a(16, 12);
  for (std::size_t p = 0; p < a.pixels.size(); ++p) a.pixels[p] = {0.01f * float(p % 50), 0.2f, 0.1f, 0.5f};
  const ImageError e = ImageError::between(RgbImage::over(a, glm::dvec3(0)), RgbImage::over(a, glm::dvec3(0)));
  EXPECT_EQ(e.psnr_dB, ImageError::kPerfect);
  EXPECT_NEAR(e.ssim, 1.0, 1e-12);
  EXPECT_EQ(e.maxAbs, 0.0);
}

TEST(ImageError, AConstantOffsetHasItsKnownPsnr) {
  Image a(16, 16), b(16, 16);
  for (std::size_t p = 0; p < a.pixels.size(); ++p) {
    a.pixels[p] = {0.5f, 0.5f, 0.5f, 1.0f};
    b.pixels[p] = {0.6f, 0.6f, 0.6f, 1.0f};
  }
  const ImageError e = ImageError::between(RgbImage::over(a, glm::dvec3(0)), RgbImage::over(b, glm::dvec3(0)));
  EXPECT_NEAR(e.psnr_dB, 20.0, 1e-4);  // MSE 0.01
  EXPECT_NEAR(e.maxAbs, 0.1, 1e-6);
  EXPECT_LT(e.ssim, 1.0);
  // Transparent pixels show the background.
  const RgbImage over = RgbImage::over(Image(2, 2), glm::dvec3(1, 0, 0));
  EXPECT_EQ(over.pixels[3], glm::vec3(1, 0, 0));
}

// Bands wider than a block keep their error's energy in the 8x8 block means; a checkerboard of
// the same energy averages out.
TEST(ImageError, StructuredErrorTellsBandsFromNoise) {
  Image ref(32, 32), bands(32, 32), checker(32, 32);
  for (int y = 0; y < 32; ++y)
    for (int x = 0; x < 32; ++x) {
      const std::size_t p = std::size_t(y) * 32 + std::size_t(x);
      ref.pixels[p] = {0.5f, 0.5f, 0.5f, 1.0f};
      const float band = (y / 16) % 2 ? 0.6f : 0.4f, cell = (x + y) % 2 ? 0.6f : 0.4f;
      bands.pixels[p] = {band, band, band, 1.0f};
      checker.pixels[p] = {cell, cell, cell, 1.0f};
    }
  const RgbImage r = RgbImage::over(ref, glm::dvec3(0));
  const ImageError b = ImageError::between(r, RgbImage::over(bands, glm::dvec3(0)));
  const ImageError c = ImageError::between(r, RgbImage::over(checker, glm::dvec3(0)));
  EXPECT_NEAR(b.psnr_dB, c.psnr_dB, 1e-6);  // the same energy
  EXPECT_NEAR(b.structured, 1.0, 1e-6);
  EXPECT_NEAR(c.structured, 0.0, 1e-6);
  EXPECT_EQ(ImageError::between(r, r).structured, 0.0);
}
