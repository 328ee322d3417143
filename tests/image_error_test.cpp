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
