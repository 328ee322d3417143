#pragma once
#include <glm/glm.hpp>

#include <filesystem>
#include <string>
#include <vector>

#include "classify/transfer_function.h"

namespace tvcast {

// What a frame says about itself, drawn in its margins: the study's name (top left), the frame's
// time (top right) and per modality a colour bar with its value range (bottom).
struct ColourBar {
  std::string label;               // the modality's name
  std::string units;               // the values' unit when the data gives it (drawn after the label)
  double lo = 0.0, hi = 1.0;       // values at the bar's ends
  std::vector<glm::dvec3> colours;  // along the bar, lo to hi; dimmed where values classify to zero
  // The bar of a transfer function: its colour over its colour range (the colormap range, or the
  // colour points' span), dimmed where a value is empty or not selected.
  static ColourBar of(const std::string& label, const TransferFunction& tf, int samples = 256);
};

struct FrameAnnotation {
  std::string title;
  std::string time;  // e.g. "frame 4 of 12, t = 90 s"
  std::vector<ColourBar> bars;
};

// The font the annotations are drawn with (Debian's fonts-dejavu-core, installed by the set-up).
inline const std::filesystem::path kAnnotationFont = "/usr/share/fonts/truetype/dejavu/DejaVuSans.ttf";
// Frames with a side below this many pixels are left bare: text would cover them.
inline constexpr int kAnnotationMinSide = 160;

// Draws `a` onto a frame of RGB8 pixels (width x height, x fastest, rows top to bottom) with OIIO's
// text rendering. Throws std::runtime_error naming the font when it cannot be used.
void annotate(std::vector<unsigned char>& rgb, int width, int height, const FrameAnnotation& a,
              const std::filesystem::path& font = kAnnotationFont);

// "frame F of N, t = S s" from the frame's start (seconds), or "frame F of N" without a timing.
std::string frameTimeLabel(int frame, int frames, const double* start_s);

}  // namespace tvcast
