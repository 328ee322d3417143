#include <gtest/gtest.h>

#include <algorithm>
#include <bit>
#include <climits>
#include <random>

#include "phantoms.h"
#include "random_scene.h"
#include "render/renderer_factory.h"
#include "study/region.h"
#include "trl/trl.h"
#include "trl/trl_codec.h"

using namespace tvcast;

namespace {
Sequence smallSequence(const std::vector<std::vector<double>>& frames, VoxelType type = VoxelType::UInt8) {
  std::vector<Volume> vols;
  for (const auto& f : frames) {
    Volume v(Dims{int(f.size()), 1, 1}, type);
    for (std::size_t i = 0; i < f.size(); ++i) v.set(i, f[i]);
    vols.push_back(v);
  }
  return Sequence::fromFrames("s", std::move(vols));
}

std::vector<Volume> decodedFrames(const Trl& trl) {
  std::vector<Volume> dec;
  for (int t = 0; t < trl.frames(); ++t) dec.push_back(trl.decode(t));
  return dec;
}

// The cursor at frame t: every voxel's value is frame t's, and its next change the first later
// frame whose decoded value differs (frames() if none).
void expectCursorAt(const Trl& trl, const std::vector<Volume>& dec, int t, const std::string& where) {
  const int nf = trl.frames();
  for (std::size_t v = 0; v < dec[0].dims().count(); ++v) {
    ASSERT_EQ(trl.valueAtCursor(v), dec[std::size_t(t)].get(v)) << where << " voxel " << v;
    int expected = nf;
    for (int u = t + 1; u < nf; ++u)
      if (dec[std::size_t(u)].get(v) != dec[std::size_t(t)].get(v)) {
        expected = u;
        break;
      }
    ASSERT_EQ(trl.nextChange(v), expected) << where << " voxel " << v;
  }
}
}  // namespace

TEST(Trl, DecodingEveryFrameGivesTheFramesBack) {
  for (unsigned seed = 1; seed <= 120; ++seed) {
    const auto scene = scenes::makeRandomScene(seed);
    const Sequence& s = scene.sequence;
    const double thr = scene.tf.emptyThreshold;
    const Trl trl = Trl::build(s, scene.tf);
    for (int t = 0; t < s.frameCount(); ++t) {
      const Volume raw = s.frame(t), dec = trl.decode(t);
      for (std::size_t v = 0; v < raw.dims().count(); ++v) {
        if (raw.get(v) >= thr) {
          ASSERT_EQ(dec.get(v), raw.get(v)) << "seed " << seed << " frame " << t << " voxel " << v;
        } else {
          ASSERT_LT(dec.get(v), thr) << "an empty voxel decodes empty";
        }
        ASSERT_EQ(trl.valueAt(v, t), dec.get(v));
      }
    }
  }
}

TEST(Trl, NextChangeMatchesDecodedFrames) {
  for (unsigned seed = 1; seed <= 80; ++seed) {
    const auto scene = scenes::makeRandomScene(seed);
    Trl trl = Trl::build(scene.sequence, scene.tf);
    const std::vector<Volume> dec = decodedFrames(trl);
    for (int t = 0; t < trl.frames(); ++t) {
      trl.seek(t);
      expectCursorAt(trl, dec, t, "seed " + std::to_string(seed) + " frame " + std::to_string(t));
    }
    // Back to the start through a rewind.
    trl.seek(0);
    for (std::size_t v = 0; v < dec[0].dims().count(); ++v) ASSERT_EQ(trl.valueAtCursor(v), dec[0].get(v));
  }
}

TEST(Trl, SeekReportsTheVoxelsThatChange) {
  const Sequence s = smallSequence({{5, 50, 60, 70}, {5, 51, 60, 70}, {5, 51, 61, 72}});
  TransferFunction tf;
  tf.emptyThreshold = 10;
  Trl trl = Trl::build(s, tf);
  std::vector<std::uint32_t> changed;
  trl.seek(1, &changed);
  EXPECT_EQ(changed, (std::vector<std::uint32_t>{1}));
  changed.clear();
  trl.seek(2, &changed);
  EXPECT_EQ(changed, (std::vector<std::uint32_t>{2, 3}));
}

TEST(Trl, EmptyVoxelChangesAreCodedOnlyBesideNonEmptyVoxels) {
  // Threshold 50. Frame 1: voxel 0 changes 10 -> 20 with only empty neighbours (not coded);
  // voxel 3 changes 10 -> 30 beside voxel 2 at 100 (coded). Frame 2: voxel 0 changes to 5 while its
  // neighbour voxel 1 becomes 80 (both coded); voxel 4 changes 10 -> 20 beside voxel 3 at 30, empty
  // (not coded). Voxel 2 never changes.
  const Sequence s = smallSequence({{10, 10, 100, 10, 10}, {20, 10, 100, 30, 10}, {5, 80, 100, 30, 20}});
  TransferFunction tf;
  tf.emptyThreshold = 50;
  const Trl trl = Trl::build(s, tf);
  const std::vector<double> f1 = {10, 10, 100, 30, 10}, f2 = {5, 80, 100, 30, 10};
  for (std::size_t v = 0; v < 5; ++v) {
    EXPECT_EQ(trl.decode(1).get(v), f1[v]) << "frame 1 voxel " << v;
    EXPECT_EQ(trl.decode(2).get(v), f2[v]) << "frame 2 voxel " << v;
  }
  EXPECT_TRUE(trl.isChanging(0));
  EXPECT_TRUE(trl.isChanging(1));
  EXPECT_FALSE(trl.isChanging(2));
  EXPECT_TRUE(trl.isChanging(3));
  EXPECT_FALSE(trl.isChanging(4));
  EXPECT_EQ(trl.stats().changingVoxels, 3u);
  EXPECT_EQ(trl.stats().codes, 8u);  // 2 + 2 + 1 + 2 + 1
  EXPECT_DOUBLE_EQ(trl.stats().maxDecodeError, 10.0);
  EXPECT_NEAR(trl.stats().rmsDecodeError, std::sqrt((100.0 + 100.0) / 15.0), 1e-12);
  // A voxel outside the region does not make its neighbours' changes visible.
  const std::vector<std::uint8_t> inside = {1, 1, 0, 1, 1};
  const Trl clipped = Trl::build(s, tf, 0.0, &inside);
  EXPECT_EQ(clipped.decode(1).get(3), 10.0);
}

// Every sample that can reach a pixel sees the raw values: brute force on the decoded TRL gives
// brute force's frames on the raw frames, bit for bit, with regions and for any time spans, so a
// frame depends on its own data only (docs/exactness.md §6).
TEST(Trl, DecodedFramesRenderAsTheRawFramesForAnySpans) {
  int nonEmpty = 0, staleSomewhere = 0;
  for (unsigned seed = 1; seed <= 160; ++seed) {
    const auto scene = scenes::makeRandomScene(seed);
    std::mt19937 rng(seed);
    std::shared_ptr<const SampleRegion> in;
    if (seed % 3 == 0) {
      const Dims d = scene.sequence.dims();
      const glm::dmat4& w = scene.sequence.worldFromIndex();
      const glm::dvec3 centre(w * glm::dvec4((d.x - 1) / 2.0, (d.y - 1) / 2.0, (d.z - 1) / 2.0, 1));
      const double radius = glm::length(glm::dvec3(w * glm::dvec4(d.x, d.y, d.z, 0))) * 0.5;
      in = scenes::randomRegion(rng, centre, radius).inIndexSpace(w);
    }
    ModalityData raw = makeModalityData(scene.sequence, scene.tf, 0.0, in);
    raw.decoded = scene.sequence;
    RenderSettings rs = scene.settings;
    rs.method = Method::BfSl1;
    auto frames = [&](const ModalityData& data) {
      std::vector<Image> out;
      auto r = makeRenderer(data, scene.camera, rs);
      r->preprocess();
      r->render(0, data.trl->frames() - 1, [&](int, const Image& im, const FrameStats&) { out.push_back(im); });
      return out;
    };
    const std::vector<Image> ref = frames(raw);
    for (const Image& im : ref)
      for (const Rgba& p : im.pixels) nonEmpty += p.a > 0 ? 1 : 0;
    const int nf = scene.sequence.frameCount();
    for (int span : {0, std::uniform_int_distribution<int>(1, std::max(1, nf - 1))(rng)}) {
      const ModalityData coded = makeModalityData(scene.sequence, scene.tf, 0.0, in, span);
      staleSomewhere += coded.trl->stats().maxDecodeError > 0 ? 1 : 0;
      const std::vector<Image> got = frames(coded);
      ASSERT_EQ(got.size(), ref.size());
      for (std::size_t f = 0; f < ref.size(); ++f)
        ASSERT_TRUE(got[f] == ref[f]) << "seed " << seed << " spans of " << span << " frame " << f;
    }
  }
  EXPECT_GT(nonEmpty, 1000);      // the scenes are not all empty
  EXPECT_GT(staleSomewhere, 20);  // and many leave empty changes uncoded
}

TEST(Trl, TableOneRatiosAsThePaperDefinesThem) {
  // 4 voxels, 2 frames, uint8: voxel 3 changes once, all others static.
  const Sequence s = smallSequence({{0, 100, 200, 30}, {0, 100, 200, 40}});
  TransferFunction tf;
  tf.emptyThreshold = 1;
  tf.selection = {ValueRange{150, 255}};
  const Trl trl = Trl::build(s, tf);
  EXPECT_DOUBLE_EQ(trl.rSel(), 2.0 / 8.0);              // voxel 2 at both frames
  EXPECT_DOUBLE_EQ(trl.rCoh(), 5.0 / 8.0);              // 1 + 1 + 1 + 2 codes
  EXPECT_EQ(trl.paperBytes(), (4u + 5u) * 2u);          // sum of (1 + ncodes) * (nb + 1)
  EXPECT_DOUBLE_EQ(trl.rOccPaper(), 18.0 / 8.0);
  EXPECT_DOUBLE_EQ(trl.rOcc(), double(trl.bytes()) / 8.0);
  ASSERT_TRUE(trl.selectedVoxels());
  EXPECT_EQ(trl.selectedVoxels()->lo.x, 2.0);
  EXPECT_EQ(trl.selectedVoxels()->hi.x, 2.0);
  EXPECT_EQ(trl.nonEmptyVoxels()->lo.x, 1.0);
  EXPECT_EQ(trl.nonEmptyVoxels()->hi.x, 3.0);
}

TEST(Trl, StaticVoxelsPayForNoCodes) {
  std::vector<std::vector<double>> frames(5, std::vector<double>(1000, 77.0));
  for (int t = 0; t < 5; ++t) frames[std::size_t(t)][500] = 100 + t;
  const Trl trl = Trl::build(smallSequence(frames), TransferFunction{});
  EXPECT_EQ(trl.stats().changingVoxels, 1u);
  // The dense values, the bit set with its ranks and word bases, one cursor and five codes.
  EXPECT_LT(trl.bytes(), 1000u + 1000u / 8 + 2 * 4 * (1000u / 64 + 2) + 1 + 5 * 2 + 8);
}

TEST(Trl, ManyFramesUseWideFrameNumbers) {
  std::vector<std::vector<double>> frames;
  for (int t = 0; t < 300; ++t) frames.push_back({double(t % 2 ? 100 : 200), 50.0});
  const Trl trl = Trl::build(smallSequence(frames), TransferFunction{});
  for (int t : {0, 1, 254, 255, 256, 299}) EXPECT_EQ(trl.valueAt(0, t), t % 2 ? 100.0 : 200.0) << t;
  EXPECT_EQ(trl.decode(299).get(1), 50.0);
}

TEST(Trl, ToleranceLeavesSmallChangesUncoded) {
  const Sequence s = smallSequence({{100, 100}, {102, 110}, {99, 130}}, VoxelType::Float32);
  TransferFunction tf;
  tf.emptyThreshold = 10;
  const Trl trl = Trl::build(s, tf, 3.0);
  EXPECT_EQ(trl.decode(2).get(0), 100.0);  // 100 -> 102 -> 99: within 3 of the coded 100
  EXPECT_EQ(trl.decode(1).get(1), 110.0);
  EXPECT_EQ(trl.decode(2).get(1), 130.0);
  EXPECT_DOUBLE_EQ(trl.stats().maxDecodeError, 2.0);
}

// Seeks in any order (forward by one or more frames, back through a rewind) leave the cursors
// where a fresh TRL seeking straight there would, and report exactly the voxels whose code changes.
TEST(Trl, SeeksInAnyOrderMatchTheDecodedFrames) {
  for (unsigned seed = 1; seed <= 60; ++seed) {
    const auto scene = scenes::makeRandomScene(seed);
    Trl trl = Trl::build(scene.sequence, scene.tf);
    const int nf = trl.frames();
    const std::vector<Volume> dec = decodedFrames(trl);
    std::uint32_t state = seed * 2654435761u;
    for (int step = 0; step < 12; ++step) {
      state = state * 1664525u + 1013904223u;
      const int from = trl.cursorFrame(), t = int((state >> 8) % std::uint32_t(nf));
      std::vector<std::uint32_t> changed;
      trl.seek(t, &changed);
      ASSERT_EQ(trl.cursorFrame(), t);
      expectCursorAt(trl, dec, t, "seed " + std::to_string(seed) + " " + std::to_string(from) + " -> " + std::to_string(t));
      if (t == from + 1) {  // one frame forward: the voxels whose decoded value changes, ascending
        std::vector<std::uint32_t> expected;
        for (std::size_t v = 0; v < dec[0].dims().count(); ++v)
          if (dec[std::size_t(t)].get(v) != dec[std::size_t(from)].get(v)) expected.push_back(std::uint32_t(v));
        ASSERT_EQ(changed, expected) << "seed " << seed;
      }
    }
  }
}

namespace {
// ThreadsSeekAndMarkTheChangedVoxels on one grid and thread count.
void expectSeeksAndMarks(const Dims& dims, int threads) {
  const Sequence s = makeNoise(dims, 6, 0.3, 0.4, 7, glm::dvec3(1.0));
  TransferFunction tf;
  tf.emptyThreshold = 100;
  Trl listing = Trl::build(s, tf, 0.0, nullptr, 0, threads), marking = Trl::build(s, tf, 0.0, nullptr, 0, threads);
  const std::vector<Volume> dec = decodedFrames(listing);
  const std::size_t nv = dec[0].dims().count();
  std::vector<std::uint64_t> marks((nv + 63) / 64, 0);
  auto marked = [&](std::size_t v) { return (marks[v >> 6] >> (v & 63)) & 1u; };
  for (int t = 1; t < listing.frames(); ++t) {
    std::vector<std::uint32_t> expected, changed;
    for (std::size_t v = 0; v < nv; ++v)
      if (dec[std::size_t(t)].get(v) != dec[std::size_t(t - 1)].get(v)) expected.push_back(std::uint32_t(v));
    ASSERT_FALSE(expected.empty());
    listing.seek(t, &changed);
    EXPECT_EQ(changed, expected) << threads << " threads, frame " << t;
    std::fill(marks.begin(), marks.end(), 0);
    std::pair<glm::ivec3, glm::ivec3> box;
    const auto range = marking.seekMarking(t, marks.data(), &box);
    ASSERT_TRUE(range.has_value());
    EXPECT_EQ(range->first, expected.front());
    EXPECT_EQ(range->second, expected.back());
    glm::ivec3 lo(INT_MAX), hi(INT_MIN);
    for (const std::uint32_t v : expected) {
      const glm::ivec3 p(int(v % std::uint32_t(dims.x)), int(v / std::uint32_t(dims.x) % std::uint32_t(dims.y)),
                         int(v / (std::uint32_t(dims.x) * std::uint32_t(dims.y))));
      lo = glm::min(lo, p), hi = glm::max(hi, p);
    }
    EXPECT_EQ(box.first, lo) << threads << " threads, frame " << t;
    EXPECT_EQ(box.second, hi) << threads << " threads, frame " << t;
    std::size_t count = 0;
    for (const std::uint64_t w : marks) count += std::size_t(std::popcount(w));
    EXPECT_EQ(count, expected.size());
    for (const std::uint32_t v : expected) ASSERT_TRUE(marked(v)) << threads << " threads, frame " << t;
    expectCursorAt(marking, dec, t, std::to_string(threads) + " threads");
  }
  std::vector<std::uint64_t> none((nv + 63) / 64, 0);
  EXPECT_FALSE(marking.seekMarking(marking.frames() - 1, none.data()).has_value());  // no step, no change
}
}  // namespace

// On a grid of several word chunks seek walks them on the threads: for any number of threads,
// every forward step reports (seek) or marks (seekMarking) exactly the voxels whose decoded value
// changes, ascending, with their box, and the cursor values are the decoded frame's. Rows of 90
// voxels: words within a row and across two; the second grid ends inside a word.
TEST(Trl, ThreadsSeekAndMarkTheChangedVoxels) {
  for (const Dims dims : {Dims{90, 64, 64}, Dims{90, 61, 61}})  // 5760 words: 3 chunks; 5233 words
    for (int threads : {1, 2, 3}) expectSeeksAndMarks(dims, threads);
}

// Sparse changes, two in one word of a row: the box spans both (a word within a row gives the box
// its first and last change).
TEST(Trl, SeekMarkingBoxesTheChangesOfAWord) {
  const Dims d{128, 2, 2};
  std::vector<Volume> frames(3, Volume(d, VoxelType::UInt8));
  frames[1].set(d.linear(3, 0, 0), 50);
  frames[1].set(d.linear(40, 0, 0), 50);
  frames[2].set(d.linear(70, 1, 1), 50);  // and frame 1's two turn empty again
  frames[2].set(d.linear(120, 1, 1), 50);
  TransferFunction tf;
  tf.emptyThreshold = 1;
  Trl trl = Trl::build(Sequence::fromFrames("s", std::move(frames)), tf);
  std::vector<std::uint64_t> marks((d.count() + 63) / 64, 0);
  std::pair<glm::ivec3, glm::ivec3> box;
  ASSERT_TRUE(trl.seekMarking(1, marks.data(), &box));
  EXPECT_EQ(box.first, glm::ivec3(3, 0, 0));
  EXPECT_EQ(box.second, glm::ivec3(40, 0, 0));
  ASSERT_TRUE(trl.seekMarking(2, marks.data(), &box));
  EXPECT_EQ(box.first, glm::ivec3(3, 0, 0));
  EXPECT_EQ(box.second, glm::ivec3(120, 1, 1));
  int count = 0;
  for (const std::uint64_t w : marks) count += std::popcount(w);
  EXPECT_EQ(count, 4);  // marks add up
}

// A grid of several voxel chunks is coded by the threads: the TRL is the same for any number of
// them, and still decodes to the frames.
TEST(Trl, ThreadsCodeTheSameTrl) {
  const Sequence s = makeNoise(Dims{90, 64, 64}, 6, 0.3, 0.4, 7, glm::dvec3(1.0));  // 368640 voxels: 2 chunks
  TransferFunction tf;
  tf.emptyThreshold = 100;
  tf.selection = {ValueRange{150, 255}};
  for (double tolerance : {0.0, 4.0}) {
    const Trl one = Trl::build(s, tf, tolerance, nullptr, 0, 1), three = Trl::build(s, tf, tolerance, nullptr, 4, 3),
              oneSpans = Trl::build(s, tf, tolerance, nullptr, 4, 1), threeNoSpans = Trl::build(s, tf, tolerance, nullptr, 0, 3);
    EXPECT_EQ(TrlCodec::serialize(one), TrlCodec::serialize(threeNoSpans));
    EXPECT_EQ(TrlCodec::serialize(oneSpans), TrlCodec::serialize(three));
    EXPECT_EQ(one.stats().codes, threeNoSpans.stats().codes);
    EXPECT_EQ(one.stats().selectedValues, threeNoSpans.stats().selectedValues);
    EXPECT_EQ(one.stats().maxDecodeError, threeNoSpans.stats().maxDecodeError);
    EXPECT_EQ(one.stats().rmsDecodeError, threeNoSpans.stats().rmsDecodeError);
    EXPECT_EQ(one.nonEmptyVoxels()->lo, threeNoSpans.nonEmptyVoxels()->lo);
    for (int t = 0; t < s.frameCount(); ++t) {
      const Volume raw = s.frame(t), dec = threeNoSpans.decode(t);
      for (std::size_t v = 0; v < raw.dims().count(); ++v)
        if (raw.get(v) >= tf.emptyThreshold && dec.get(v) >= tf.emptyThreshold)
          ASSERT_LE(std::abs(raw.get(v) - dec.get(v)), tolerance) << "frame " << t << " voxel " << v;
    }
  }
}

namespace {
// The TRL's boxes of the voxels non-empty and selected at some frame against its decoded frames'
// (inside the region, if any); true when there is a non-empty box.
bool expectTemporalBoxes(const Trl& trl, const TransferFunction& tf, const std::vector<std::uint8_t>* inside,
                         const std::string& what) {
  const Dims d = trl.dims();
  glm::ivec3 nlo(INT_MAX), nhi(INT_MIN), slo(INT_MAX), shi(INT_MIN);
  for (int t = 0; t < trl.frames(); ++t) {
    const Volume v = trl.decode(t);
    for (std::size_t n = 0; n < d.count(); ++n) {
      if (inside && !(*inside)[n]) continue;
      const double x = v.get(n);
      if (x < tf.emptyThreshold) continue;
      const glm::ivec3 p(int(n % std::size_t(d.x)), int((n / std::size_t(d.x)) % std::size_t(d.y)),
                         int(n / (std::size_t(d.x) * std::size_t(d.y))));
      nlo = glm::min(nlo, p), nhi = glm::max(nhi, p);
      if (tf.selected(x)) slo = glm::min(slo, p), shi = glm::max(shi, p);
    }
  }
  EXPECT_EQ(trl.nonEmptyVoxels().has_value(), nlo.x <= nhi.x) << what;
  EXPECT_EQ(trl.selectedVoxels().has_value(), slo.x <= shi.x) << what;
  if (trl.nonEmptyVoxels()) {
    EXPECT_EQ(trl.nonEmptyVoxels()->lo, glm::dvec3(nlo)) << what;
    EXPECT_EQ(trl.nonEmptyVoxels()->hi, glm::dvec3(nhi)) << what;
  }
  if (trl.selectedVoxels()) {
    EXPECT_EQ(trl.selectedVoxels()->lo, glm::dvec3(slo)) << what;
    EXPECT_EQ(trl.selectedVoxels()->hi, glm::dvec3(shi)) << what;
  }
  return trl.nonEmptyVoxels().has_value();
}
}  // namespace

// The boxes of the voxels non-empty and selected at some frame, against the decoded frames, with
// and without a region, in core and with time spans.
TEST(Trl, TemporalBoxesMatchTheDecodedFrames) {
  std::mt19937 rng(17);
  int boxes = 0;
  for (unsigned seed = 1; seed <= 60; ++seed) {
    const auto scene = scenes::makeRandomScene(seed);
    const Dims d = scene.sequence.dims();
    std::vector<std::uint8_t> inside(d.count());
    for (auto& f : inside) f = std::uint8_t(rng() % 4 != 0);
    for (int variant = 0; variant < 3; ++variant) {
      const bool region = variant == 1;
      const int spans = variant == 2 ? 2 : 0;
      const Trl trl = Trl::build(scene.sequence, scene.tf, 0.0, region ? &inside : nullptr, spans);
      boxes += expectTemporalBoxes(trl, scene.tf, region ? &inside : nullptr,
                                   "seed " + std::to_string(seed) + " variant " + std::to_string(variant));
    }
  }
  EXPECT_GT(boxes, 100);
}

// The same on rows of 64 voxels and more, with few non-empty voxels: frame 0 is classified a run
// of 64 voxels at a time, and a run within a row adds only its first and last voxel of a class.
TEST(Trl, TemporalBoxesOfLongRowsMatchTheDecodedFrames) {
  std::mt19937 rng(29);
  auto pick = [&](int lo, int hi) { return lo + int(rng() % unsigned(hi - lo + 1)); };
  TransferFunction tf;
  tf.emptyThreshold = 10;
  tf.selection = {ValueRange{200, 255}};
  int boxes = 0;
  for (int scene = 0; scene < 40; ++scene) {
    const Dims d{scene % 2 ? 64 * pick(1, 3) : pick(65, 200), pick(1, 4), pick(1, 3)};
    std::vector<Volume> frames;
    const int count = pick(1, 3);
    for (int t = 0; t < count; ++t) {
      Volume v(d, VoxelType::UInt8);
      for (int n = pick(0, 6); n > 0; --n) v.set(std::size_t(rng() % d.count()), double(pick(10, 255)));
      frames.push_back(std::move(v));
    }
    std::vector<std::uint8_t> inside(d.count());
    for (auto& f : inside) f = std::uint8_t(rng() % 8 != 0);
    const Sequence s = Sequence::fromFrames("s", std::move(frames));
    for (int region = 0; region < 2; ++region)
      boxes += expectTemporalBoxes(Trl::build(s, tf, 0.0, region ? &inside : nullptr), tf, region ? &inside : nullptr,
                                   "scene " + std::to_string(scene) + " region " + std::to_string(region));
  }
  EXPECT_GT(boxes, 50);
}
