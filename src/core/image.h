#pragma once
#include <vector>

#include "core/large_allocator.h"
#include "core/rgba.h"

namespace tvcast {

// Premultiplied RGBA, row-major, row 0 at the top. The pixels from the LargeAllocator: a frame
// of 800x800 (10 MB) on huge pages (a renderer makes an image per frame; docs/trl.md).
struct Image {
  int width = 0, height = 0;
  LargeVector<Rgba> pixels;
  Image() = default;
  Image(int w, int h) : width(w), height(h), pixels(std::size_t(w) * std::size_t(h)) {}
  Rgba& at(int x, int y) { return pixels[std::size_t(y) * std::size_t(width) + std::size_t(x)]; }
  const Rgba& at(int x, int y) const { return pixels[std::size_t(y) * std::size_t(width) + std::size_t(x)]; }
  bool operator==(const Image&) const = default;
};

}  // namespace tvcast
