#include <gtest/gtest.h>

#include "output/annotation.h"

using namespace tvcast;

namespace {
FrameAnnotation sample() {
  TransferFunction tf;
  tf.colormap = "hot";
  tf.colormapRange = {0, 2800};
  tf.emptyThreshold = 300;
  tf.opacity = {{0, 0.5}, {2800, 0.5}};
  FrameAnnotation a;
  a.title = "brain-spect-mr";
  a.time = frameTimeLabel(3, 12, nullptr);
  a.bars = {ColourBar::of("spect", tf)};
  return a;
}

// Pixels that differ from the bare frame, and whether any lies in the frame's middle half.
int changed(const std::vector<unsigned char>& a, const std::vector<unsigned char>& b, int w, int h, bool& middle) {
  int n = 0;
  middle = false;
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x) {
      const std::size_t p = (std::size_t(y) * std::size_t(w) + std::size_t(x)) * 3;
      if (a[p] == b[p] && a[p + 1] == b[p + 1] && a[p + 2] == b[p + 2]) continue;
      ++n;
      middle = middle || (x > w / 4 && x < 3 * w / 4 && y > h / 4 && y < 3 * h / 4);
    }
  return n;
}
}  // namespace

TEST(Annotation, DrawsTitleTimeAndColourBarsInTheMarginsOnly) {
  const int w = 320, h = 240;
  const std::vector<unsigned char> bare(std::size_t(w) * h * 3, 40);
  std::vector<unsigned char> drawn = bare;
  annotate(drawn, w, h, sample());
  bool middle = true;
  EXPECT_GT(changed(bare, drawn, w, h, middle), 500);
  EXPECT_FALSE(middle);
  const std::vector<unsigned char> again = [&] {
    std::vector<unsigned char> d = bare;
    annotate(d, w, h, sample());
    return d;
  }();
  EXPECT_EQ(again, drawn);  // the same pixels every time
}

TEST(Annotation, AUnitIsDrawnAfterTheLabel) {
  const int w = 320, h = 240;
  const std::vector<unsigned char> bare(std::size_t(w) * h * 3, 40);
  std::vector<unsigned char> plain = bare, withUnit = bare;
  annotate(plain, w, h, sample());
  FrameAnnotation a = sample();
  a.bars[0].units = "Bq/mL";
  annotate(withUnit, w, h, a);
  // The unit's text lies right of the label, in the bottom margin only.
  int more = 0;
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x) {
      const std::size_t p = (std::size_t(y) * std::size_t(w) + std::size_t(x)) * 3;
      if (plain[p] == withUnit[p]) continue;
      ++more;
      EXPECT_GT(y, h * 3 / 4);
    }
  EXPECT_GT(more, 40);
}

TEST(Annotation, SmallFramesStayBare) {
  const int w = kAnnotationMinSide - 1, h = 200;
  const std::vector<unsigned char> bare(std::size_t(w) * h * 3, 40);
  std::vector<unsigned char> drawn = bare;
  annotate(drawn, w, h, sample());
  EXPECT_EQ(drawn, bare);
}

TEST(Annotation, AMissingFontIsAnErrorNamingIt) {
  std::vector<unsigned char> rgb(320 * 240 * 3, 0);
  try {
    annotate(rgb, 320, 240, sample(), "/nonexistent/font.ttf");
    FAIL() << "no error";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("/nonexistent/font.ttf"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("fonts-dejavu-core"), std::string::npos) << e.what();
  }
}

TEST(Annotation, ColourBarsDimWhatClassifiesToZero) {
  TransferFunction tf;
  tf.colors = {{0, glm::dvec3(1, 0, 0)}, {100, glm::dvec3(1, 0, 0)}};
  tf.opacity = {{0, 1.0}, {100, 1.0}};
  tf.emptyThreshold = 10;
  tf.selection = {{50, 100}};
  const ColourBar b = ColourBar::of("m", tf, 101);
  EXPECT_DOUBLE_EQ(b.lo, 0);
  EXPECT_DOUBLE_EQ(b.hi, 100);
  EXPECT_DOUBLE_EQ(b.colours[5].x, 0.25);   // empty
  EXPECT_DOUBLE_EQ(b.colours[30].x, 0.25);  // not selected
  EXPECT_DOUBLE_EQ(b.colours[70].x, 1.0);
}

TEST(Annotation, FrameTimeLabels) {
  const double t = 90.0, u = 2.5;
  EXPECT_EQ(frameTimeLabel(4, 12, &t), "frame 5 of 12, t = 90 s");
  EXPECT_EQ(frameTimeLabel(1, 12, &u), "frame 2 of 12, t = 2.5 s");
  EXPECT_EQ(frameTimeLabel(0, 3, nullptr), "frame 1 of 3");
}
