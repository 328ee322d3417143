#include <gtest/gtest.h>

#include <numeric>

#include "output/video_writer.h"

using namespace tvcast;

TEST(VideoWriter, ConstantRateFramesLastOneOverFps) {
  VideoSpec spec;
  spec.fps = 4;
  const std::vector<long long> d = VideoWriter::frameDurations_ms(spec, {10, 60, 300});
  EXPECT_EQ(d, (std::vector<long long>{250, 250, 250}));
}

TEST(VideoWriter, TrueTimeFramesAreProportionalAndSumToTheLength) {
  VideoSpec spec;
  spec.timeTrue = true;
  spec.length_s = 7.0;
  const std::vector<double> real = {30, 30, 60, 60, 120, 120, 300, 1e-3};
  const std::vector<long long> d = VideoWriter::frameDurations_ms(spec, real);
  EXPECT_EQ(std::accumulate(d.begin(), d.end(), 0LL), 7000);  // to the millisecond
  const double total = std::accumulate(real.begin(), real.end(), 0.0);
  for (std::size_t f = 0; f + 1 < real.size(); ++f) EXPECT_NEAR(double(d[f]), 7000.0 * real[f] / total, 1.0) << f;
  EXPECT_GE(d.back(), 1);  // a frame too short for a millisecond is still shown
  spec.length_s = 0;  // frames / fps
  spec.fps = 2;
  const std::vector<long long> e = VideoWriter::frameDurations_ms(spec, {1, 3});
  EXPECT_EQ(e, (std::vector<long long>{250, 750}));
}
