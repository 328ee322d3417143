#pragma once
#include <filesystem>
#include <vector>

#include <glm/glm.hpp>

#include "core/image.h"

namespace tvcast {

// 8-bit RGB of a premultiplied image composited over `background` (linear values, rounded).
std::vector<unsigned char> toRgb8(const Image& image, const glm::dvec3& background);

// Writers through OpenImageIO; each throws std::runtime_error naming the file on failure.
void writePng(const std::filesystem::path& path, const Image& image, const glm::dvec3& background);
// RGB8 pixels (toRgb8's layout) as a PNG.
void writePngRgb8(const std::filesystem::path& path, const std::vector<unsigned char>& rgb, int width, int height);
// Float RGBA (premultiplied, as composited), for accuracy work.
void writeExr(const std::filesystem::path& path, const Image& image);
// An animated GIF, looping, at `fps` frames per second; frames are 8-bit RGB of one size.
void writeGif(const std::filesystem::path& path, const std::vector<std::vector<unsigned char>>& frames, int width,
              int height, int fps);

// Reads an 8-bit RGB PNG back (tests and comparisons).
std::vector<unsigned char> readRgb8(const std::filesystem::path& path, int& width, int& height);

// Number of subimages (animation frames) in an image file.
int imageFrameCount(const std::filesystem::path& path);

}  // namespace tvcast
