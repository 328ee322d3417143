#include "output/annotation.h"

#include <OpenImageIO/imagebuf.h>
#include <OpenImageIO/imagebufalgo.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <stdexcept>

namespace tvcast {

namespace OIIO = OIIO_NAMESPACE;

ColourBar ColourBar::of(const std::string& label, const TransferFunction& tf, int samples) {
  ColourBar b;
  b.label = label;
  if (tf.colors.empty()) {
    b.lo = tf.colormapRange.lo;
    b.hi = tf.colormapRange.hi;
  } else {
    b.lo = tf.colors.front().value;
    b.hi = tf.colors.back().value;
  }
  for (int i = 0; i < samples; ++i) {
    const double v = b.lo + (b.hi - b.lo) * (samples > 1 ? double(i) / (samples - 1) : 0.0);
    const bool zero = tf.empty(v) || !tf.selected(v) || !(tf.opacityAt(v) > 0.0);
    b.colours.push_back(tf.colorAt(v) * (zero ? 0.25 : 1.0));
  }
  return b;
}

std::string frameTimeLabel(int frame, int frames, const double* start_s) {
  char s[96];
  if (!start_s) {
    std::snprintf(s, sizeof s, "frame %d of %d", frame + 1, frames);
  } else {
    const double t = *start_s;
    std::snprintf(s, sizeof s, std::abs(t) < 100 && t != std::floor(t) ? "frame %d of %d, t = %.1f s" : "frame %d of %d, t = %.0f s",
                  frame + 1, frames, t);
  }
  return s;
}

namespace {

std::string number(double v) {
  char s[32];
  const double a = std::abs(v);
  std::snprintf(s, sizeof s, a != 0 && (a < 0.01 || a >= 1e6) ? "%.2g" : a < 10 && v != std::floor(v) ? "%.2f" : "%.0f", v);
  return s;
}

class Painter {
 public:
  Painter(std::vector<unsigned char>& rgb, int w, int h, const std::filesystem::path& font)
      : buf_(OIIO::ImageSpec(w, h, 3, OIIO::TypeDesc::UINT8), rgb.data()), font_(font.string()) {
    if (!std::filesystem::is_regular_file(font))
      throw std::runtime_error(font.string() + ": the annotations' font is missing (Debian package fonts-dejavu-core; "
                               "or \"output\": {\"annotations\": false})");
    size_ = std::clamp(h / 36, 10, 22);
  }
  int size() const { return size_; }

  void text(int x, int y, const std::string& s, OIIO::ImageBufAlgo::TextAlignX ax, OIIO::ImageBufAlgo::TextAlignY ay) {
    const float white[3] = {1.0f, 1.0f, 1.0f};
    if (!OIIO::ImageBufAlgo::render_text(buf_, x, y, s, size_, font_, white, ax, ay, 1))
      throw std::runtime_error(font_ + ": cannot draw the annotations: " + buf_.geterror());
  }

  void bar(int x, int y, int w, int h, const std::vector<glm::dvec3>& colours) {
    for (int i = 0; i < w; ++i) {
      const glm::dvec3& c = colours[std::size_t(std::lround(double(i) / std::max(w - 1, 1) * double(colours.size() - 1)))];
      const float v[3] = {float(c.x), float(c.y), float(c.z)};
      OIIO::ImageBufAlgo::fill(buf_, v, OIIO::ROI(x + i, x + i + 1, y, y + h));
    }
  }

 private:
  OIIO::ImageBuf buf_;  // wraps the caller's pixels
  std::string font_;
  int size_ = 12;
};

}  // namespace

void annotate(std::vector<unsigned char>& rgb, int w, int h, const FrameAnnotation& a, const std::filesystem::path& font) {
  if (w < kAnnotationMinSide || h < kAnnotationMinSide) return;
  using AX = OIIO::ImageBufAlgo::TextAlignX;
  using AY = OIIO::ImageBufAlgo::TextAlignY;
  Painter p(rgb, w, h, font);
  const int pad = std::max(4, p.size() / 2);
  if (!a.title.empty()) p.text(pad, pad, a.title, AX::Left, AY::Top);
  if (!a.time.empty()) p.text(w - pad, pad, a.time, AX::Right, AY::Top);
  if (a.bars.empty()) return;
  // The bars side by side along the bottom: label above, the range's ends below.
  const int n = int(a.bars.size());
  const int slot = (w - pad) / n, barW = std::min(slot - 2 * pad, w / 3), barH = std::max(6, p.size() / 2);
  const int barY = h - pad - p.size() - 2 - barH;
  for (int i = 0; i < n; ++i) {
    const ColourBar& b = a.bars[std::size_t(i)];
    const int x = pad + i * slot;
    const std::string label = b.units.empty() ? b.label : b.label + " (" + b.units + ")";
    p.text(x, barY - std::max(3, p.size() / 4), label, AX::Left, AY::Baseline);  // labels share a baseline
    p.bar(x, barY, barW, barH, b.colours);
    p.text(x, barY + barH + 2, number(b.lo), AX::Left, AY::Top);
    p.text(x + barW, barY + barH + 2, number(b.hi), AX::Right, AY::Top);
  }
}

}  // namespace tvcast
