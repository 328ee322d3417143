#include "output/image_io.h"

#include <OpenImageIO/imageio.h>

#include <algorithm>
#include <cmath>
#include <stdexcept>

namespace tvcast {

namespace OIIO = OIIO_NAMESPACE;

std::vector<unsigned char> toRgb8(const Image& image, const glm::dvec3& bg) {
  std::vector<unsigned char> out(std::size_t(image.width) * std::size_t(image.height) * 3);
  for (std::size_t p = 0; p < image.pixels.size(); ++p) {
    const Rgba& c = image.pixels[p];
    const double rgb[3] = {c.r + (1.0 - c.a) * bg.x, c.g + (1.0 - c.a) * bg.y, c.b + (1.0 - c.a) * bg.z};
    for (int ch = 0; ch < 3; ++ch)
      out[p * 3 + std::size_t(ch)] = (unsigned char)std::lround(std::clamp(rgb[ch], 0.0, 1.0) * 255.0);
  }
  return out;
}

namespace {
[[noreturn]] void fail(const std::filesystem::path& path, const std::string& what) {
  throw std::runtime_error(path.string() + ": " + what);
}

void writeOne(const std::filesystem::path& path, const OIIO::ImageSpec& spec, const void* data) {
  auto out = OIIO::ImageOutput::create(path.string());
  if (!out) fail(path, "cannot create an image writer: " + OIIO::geterror());
  if (!out->open(path.string(), spec)) fail(path, "cannot open for writing: " + out->geterror());
  if (!out->write_image(spec.format, data)) fail(path, "cannot write: " + out->geterror());
  if (!out->close()) fail(path, "cannot close: " + out->geterror());
}
}  // namespace

void writePng(const std::filesystem::path& path, const Image& image, const glm::dvec3& background) {
  writePngRgb8(path, toRgb8(image, background), image.width, image.height);
}

void writePngRgb8(const std::filesystem::path& path, const std::vector<unsigned char>& rgb, int width, int height) {
  writeOne(path, OIIO::ImageSpec(width, height, 3, OIIO::TypeDesc::UINT8), rgb.data());
}

void writeExr(const std::filesystem::path& path, const Image& image) {
  OIIO::ImageSpec spec(image.width, image.height, 4, OIIO::TypeDesc::FLOAT);
  spec.attribute("compression", "zip");
  writeOne(path, spec, image.pixels.data());
}

void writeGif(const std::filesystem::path& path, const std::vector<std::vector<unsigned char>>& frames, int width,
              int height, int fps) {
  if (frames.empty()) fail(path, "no frames for the animation");
  auto out = OIIO::ImageOutput::create(path.string());
  if (!out) fail(path, "cannot create a GIF writer: " + OIIO::geterror());
  std::vector<OIIO::ImageSpec> specs(frames.size(), OIIO::ImageSpec(width, height, 3, OIIO::TypeDesc::UINT8));
  for (auto& s : specs) {
    const int rate[2] = {std::max(fps, 1), 1};
    s.attribute("FramesPerSecond", OIIO::TypeRational, rate);
    s.attribute("oiio:LoopCount", 0);
  }
  if (!out->open(path.string(), int(specs.size()), specs.data())) fail(path, "cannot open: " + out->geterror());
  for (std::size_t f = 0; f < frames.size(); ++f) {
    if (f > 0 && !out->open(path.string(), specs[f], OIIO::ImageOutput::AppendSubimage))
      fail(path, "cannot append frame " + std::to_string(f) + ": " + out->geterror());
    if (!out->write_image(OIIO::TypeDesc::UINT8, frames[f].data()))
      fail(path, "cannot write frame " + std::to_string(f) + ": " + out->geterror());
  }
  if (!out->close()) fail(path, "cannot close: " + out->geterror());
}

std::vector<unsigned char> readRgb8(const std::filesystem::path& path, int& width, int& height) {
  auto in = OIIO::ImageInput::open(path.string());
  if (!in) fail(path, "cannot open: " + OIIO::geterror());
  const OIIO::ImageSpec& spec = in->spec();
  width = spec.width;
  height = spec.height;
  std::vector<unsigned char> px(std::size_t(width) * std::size_t(height) * 3);
  if (!in->read_image(0, 0, 0, 3, OIIO::TypeDesc::UINT8, px.data())) fail(path, "cannot read: " + in->geterror());
  in->close();
  return px;
}

int imageFrameCount(const std::filesystem::path& path) {
  auto in = OIIO::ImageInput::open(path.string());
  if (!in) fail(path, "cannot open: " + OIIO::geterror());
  int n = 0;
  while (in->seek_subimage(n, 0)) ++n;
  in->close();
  return n;
}

}  // namespace tvcast
