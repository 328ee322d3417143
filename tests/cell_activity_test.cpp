#include <gtest/gtest.h>

#include <climits>

#include "classify/classifier.h"
#include "core/ranked_bits.h"
#include "random_scene.h"
#include "render/index_ray.h"
#include "render/scene.h"
#include "render/temporal_summary.h"
#include "trl/cell_activity.h"

using namespace tvcast;

// The ways a built activity keeps its cells' changes, each test's activities built both ways.
constexpr CellActivity::Events kEventStores[] = {CellActivity::Events::Auto, CellActivity::Events::Lists};

namespace {

// The activity against its definition, computed by brute force from the decoded frames.
void expectMatchesDefinition(Trl& trl, const Classifier& cl, CellActivity& act, unsigned seed) {
  {
    const int nf = trl.frames();
    std::vector<std::vector<float>> lo(static_cast<std::size_t>(nf)), hi(static_cast<std::size_t>(nf));
    std::vector<Volume> dec;
    for (int t = 0; t < nf; ++t) {
      dec.push_back(trl.decode(t));
      cellRanges(dec.back(), lo[std::size_t(t)], hi[std::size_t(t)]);
    }
    const Dims d = trl.dims();
    const std::size_t nc = act.cells.count();
    auto active = [&](std::size_t c, int t) { return cl.mayContribute(lo[std::size_t(t)][c], hi[std::size_t(t)][c]); };
    auto changed = [&](std::size_t c, int t) {  // some corner voxel differs between t-1 and t
      const int i = int(c % std::size_t(act.cells.x)), j = int((c / std::size_t(act.cells.x)) % std::size_t(act.cells.y));
      const int k = int(c / (std::size_t(act.cells.x) * std::size_t(act.cells.y)));
      for (int dk = 0; dk < 2; ++dk)
        for (int dj = 0; dj < 2; ++dj)
          for (int di = 0; di < 2; ++di) {
            const std::size_t v = d.linear(std::min(i + di, d.x - 1), std::min(j + dj, d.y - 1), std::min(k + dk, d.z - 1));
            if (dec[std::size_t(t)].get(v) != dec[std::size_t(t - 1)].get(v)) return true;
          }
      return false;
    };
    std::vector<int> lastActive(nc, -1);
    for (std::size_t c = 0; c < nc; ++c) {
      int& last = lastActive[c];
      for (int t = 0; t < nf; ++t)
        if (active(c, t)) last = t;
      ASSERT_EQ(act.everActive(c), last >= 0) << "seed " << seed;
      if (last >= 0) ASSERT_EQ(int(act.stateOf(c).lastActive), last) << "seed " << seed << " cell " << c;
      for (int t = 0; t < nf; ++t) {
        std::vector<int> relevant;  // the relevant changes after t
        for (int u = t + 1; u < nf; ++u)
          if (changed(c, u) && (active(c, u - 1) || active(c, u))) relevant.push_back(u);
        const int expected = relevant.empty() ? nf : relevant.front();
        ASSERT_EQ(act.nextRelevantChange(c, t), expected) << "seed " << seed << " cell " << c << " frame " << t;
        std::vector<int> found;
        act.relevantChangesIn(c, t, nf - 1, found);
        ASSERT_EQ(found, relevant) << "seed " << seed << " cell " << c << " frame " << t;
      }
    }
    // The states (or masks) are kept for the cells with events only (a cell with events is ever
    // active), and only one of the two.
    ASSERT_EQ(act.eventMasks ? act.eventBits.size() : act.state.size(), countSetBits(act.hasEvents)) << "seed " << seed;
    ASSERT_EQ(act.eventMasks ? act.state.size() + act.eventStart.size() : act.eventBits.size(), 0u) << "seed " << seed;
    // The cursor gives the same answers from a cell's state (not read for a cell never active).
    for (int t = 0; t < nf; ++t) {
      act.seek(t);
      for (std::size_t c = 0; c < nc; ++c) {
        const bool events = (act.hasEvents[c >> 6] >> (c & 63)) & 1u;
        ASSERT_TRUE(act.everActive(c) || !events) << "seed " << seed << " cell " << c;
        if (act.everActive(c)) ASSERT_EQ(int(act.stateOf(c).next), act.nextRelevantChange(c, t));
        else ASSERT_EQ(act.nextRelevantChange(c, t), act.frames);
        ASSERT_EQ(act.live(c), lastActive[c] >= t) << "seed " << seed << " cell " << c << " frame " << t;
      }
    }
  }
}

}  // namespace

// The cell grid against its definition, with the changes kept as masks (the random scenes have up
// to 6 frames) and as lists.
TEST(CellActivity, MatchesItsDefinitionOnDecodedFrames) {
  for (unsigned seed = 1; seed <= 300; ++seed) {
    const auto scene = scenes::makeRandomScene((seed + 1) / 2);
    Trl trl = Trl::build(scene.sequence, scene.tf);
    const Classifier cl = Classifier::forVoxels(scene.tf, scene.settings.step_mm, scene.sequence.type(), scene.sequence.valueRange());
    CellActivity act = CellActivity::build(trl, cl, nullptr, 0, 0, 0, kEventStores[seed % 2]);
    ASSERT_EQ(act.eventMasks, seed % 2 == 0) << "seed " << seed;
    ASSERT_NO_FATAL_FAILURE(expectMatchesDefinition(trl, cl, act, seed));
  }
}

// A change among empty values next to a non-empty voxel is coded (docs/exactness.md §6), so a
// changing voxel can lie just past the box of the voxels non-empty at some frame, where the build
// does not look: its cells past the box are never active, and no cell of the box gets their
// changes. Rows of 100 voxels, the box ending inside a 64-cell word; plain and shaded (stencil).
TEST(CellActivity, AChangingVoxelJustPastTheNonEmptyBoxGivesItsCellsNoChange) {
  const Dims d{100, 4, 4};
  std::vector<Volume> frames(4, Volume(d, VoxelType::UInt8));
  for (int t = 0; t < 4; ++t)
    for (int x = 20; x <= 70; ++x) {
      frames[std::size_t(t)].set(x, 1, 1, 40 + 30 * ((x + t) % 3));  // changes at every frame
      frames[std::size_t(t)].set(x, 2, 2, 100);
    }
  for (int t = 1; t < 4; t += 2) frames[std::size_t(t)].set(71, 1, 1, 5);  // empty: 0, 5, 0, 5
  TransferFunction tf;
  tf.emptyThreshold = 10;
  tf.opacity = {{10, 0.1}, {255, 0.5}};
  const Sequence seq = Sequence::fromFrames("edge", std::move(frames));
  for (const CellActivity::Events events : kEventStores) {
    Trl trl = Trl::build(seq, tf);
    ASSERT_TRUE(trl.isChanging(d.linear(71, 1, 1)));  // coded: (70, 1, 1) is not empty
    ASSERT_EQ(int(trl.nonEmptyVoxels()->hi.x), 70);
    const Classifier cl = Classifier::forVoxels(tf, 1.0, seq.type(), seq.valueRange());
    CellActivity plain = CellActivity::build(trl, cl, nullptr, 0, 0, 0, events);
    ASSERT_NO_FATAL_FAILURE(expectMatchesDefinition(trl, cl, plain, 0));
    // Shaded: the same activity (a cell's own range decides it), and every change of the 8
    // corners among the changes of the 4 x 4 x 4 voxels.
    CellActivity shaded = CellActivity::build(trl, cl, nullptr, 0, 0, 1, events);
    for (std::size_t c = 0; c < plain.cells.count(); ++c) {
      ASSERT_EQ(shaded.everActive(c), plain.everActive(c)) << "cell " << c;
      if (!plain.everActive(c)) continue;
      ASSERT_EQ(shaded.stateOf(c).lastActive, plain.stateOf(c).lastActive) << "cell " << c;
      for (int t = 0; t < trl.frames(); ++t)
        ASSERT_LE(shaded.nextRelevantChange(c, t), plain.nextRelevantChange(c, t)) << "cell " << c << " frame " << t;
    }
  }
}

// forEachEverActiveIn walks the ever-active cells of a range with their last active frames, as
// everActive and stateOf give them, with the changes kept as masks and as lists; ranges of every
// length, starting and ending anywhere within 64-cell words.
TEST(CellActivity, EverActiveCellsOfARangeComeWithTheirLastActiveFrames) {
  for (unsigned seed = 1; seed <= 60; ++seed) {
    const auto scene = scenes::makeRandomScene(seed);
    Trl trl = Trl::build(scene.sequence, scene.tf);
    const Classifier cl =
        Classifier::forVoxels(scene.tf, scene.settings.step_mm, scene.sequence.type(), scene.sequence.valueRange());
    const CellActivity act = CellActivity::build(trl, cl, nullptr, 0, 0, 0, kEventStores[seed % 2]);
    const std::size_t nc = act.cells.count();
    for (std::size_t first = 0; first < nc; first += 1 + first % 37) {
      const std::size_t end = std::min(nc, first + 1 + (first * 7919) % 200);
      std::vector<std::pair<std::size_t, int>> walked, expected;
      act.forEachEverActiveIn(first, end, [&](std::size_t c, int last) { walked.emplace_back(c, last); });
      for (std::size_t c = first; c < end; ++c)
        if (act.everActive(c)) expected.emplace_back(c, int(act.stateOf(c).lastActive));
      ASSERT_EQ(walked, expected) << "seed " << seed << " cells " << first << ".." << end;
    }
  }
}

// A lazy seek leaves the states of the cells whose change fell due; nextOf answers as an eager
// seek's state does, through lazy steps forward, eager steps after lazy ones, and seeks back.
TEST(CellActivity, LazySeeksAnswerLikeEagerOnes) {
  for (unsigned seed = 1; seed <= 160; ++seed) {
    const auto scene = scenes::makeRandomScene((seed + 1) / 2);
    Trl trl = Trl::build(scene.sequence, scene.tf);
    const Classifier cl = Classifier::forVoxels(scene.tf, scene.settings.step_mm, scene.sequence.type(), scene.sequence.valueRange());
    CellActivity lazy = CellActivity::build(trl, cl, nullptr, 0, 0, 0, kEventStores[seed % 2]), eager = lazy;
    const int nf = trl.frames();
    if (nf < 2) continue;
    const std::size_t nc = lazy.cells.count();
    unsigned state = seed * 2654435761u;
    int t = 0;
    for (int step = 0; step < 3 * nf; ++step) {
      state = state * 1103515245u + 12345u;
      const unsigned r = (state >> 16) % 8;
      // Mostly one frame on (every due cell then has next == t), sometimes more, sometimes back.
      t = r < 5 ? std::min(t + 1, nf - 1) : r == 5 ? std::min(t + 2, nf - 1) : r == 6 ? int((state >> 8) % unsigned(nf)) : t;
      const bool isLazy = (state >> 24) % 3 != 0;
      lazy.seek(t, isLazy);
      eager.seek(t);
      for (std::size_t c = 0; c < nc; ++c) {
        const bool events = (eager.hasEvents[c >> 6] >> (c & 63)) & 1u;
        if (!eager.everActive(c) && !events) continue;
        ASSERT_EQ(lazy.nextOf(c, lazy.stateOf(c)), int(eager.stateOf(c).next))
            << "seed " << seed << " cell " << c << " frame " << t;
        ASSERT_EQ(lazy.nextRelevantChange(c, t), int(eager.stateOf(c).next)) << "seed " << seed << " cell " << c;
        ASSERT_EQ(lazy.live(c), eager.live(c)) << "seed " << seed << " cell " << c << " frame " << t;
        if (!isLazy) ASSERT_EQ(lazy.stateOf(c).next, eager.stateOf(c).next) << "seed " << seed << " cell " << c;
      }
    }
  }
}

// A voxel that stays "empty" still changes the samples it shares with a selected neighbour: the
// change is relevant on the cell, not on the voxel.
TEST(CellActivity, EmptyVoxelChangeNextToASelectedOneIsRelevant) {
  std::vector<Volume> frames;
  for (double empty : {10.0, 20.0}) {
    Volume v(Dims{2, 1, 1}, VoxelType::UInt8);
    v.set(0, empty);
    v.set(1, 200);
    frames.push_back(v);
  }
  const Sequence s = Sequence::fromFrames("s", frames);
  TransferFunction tf;
  tf.emptyThreshold = 5;  // 10 and 20 are not empty here: they are not selected
  tf.opacity = {{0, 0.5}, {255, 0.5}};
  tf.selection = {{100, 255}};
  Trl trl = Trl::build(s, tf);
  const CellActivity act = CellActivity::build(trl, Classifier(tf, 1.0, {0, 255}, 256));
  EXPECT_EQ(act.nextRelevantChange(0, 0), 1);
  // Interpolation between 10 and 200 falls inside a selection that neither voxel is in.
  tf.selection = {{120, 130}};
  tf.emptyThreshold = 0;
  Trl trl2 = Trl::build(s, tf);
  const CellActivity act2 = CellActivity::build(trl2, Classifier(tf, 1.0, {0, 255}, 256));
  EXPECT_TRUE(act2.everActive(0));
  EXPECT_EQ(act2.nextRelevantChange(0, 0), 1);
}

namespace {

// nf frames of two voxels, one cell, opaque everywhere, that changes at every frame: voxel 0
// alternates 200 and 150, voxel 1 stays 180.
struct AlternatingCell {
  TransferFunction tf;
  Trl trl;
  explicit AlternatingCell(int nf) {
    tf.opacity = {{0, 0.5}, {255, 0.5}};
    std::vector<Volume> frames;
    for (int t = 0; t < nf; ++t) {
      Volume v(Dims{2, 1, 1}, VoxelType::UInt8);
      v.set(0, t % 2 ? 150 : 200);
      v.set(1, 180);
      frames.push_back(v);
    }
    trl = Trl::build(Sequence::fromFrames("s", frames), tf);
  }
  CellActivity activity() { return CellActivity::build(trl, Classifier(tf, 1.0, {0, 255}, 256)); }
};

}  // namespace

// More than 256 frames: a cell that changes at every frame has more changes than a byte counts.
TEST(CellActivity, ACellChangingAtEveryOneOf300FramesKeepsEveryChange) {
  AlternatingCell cell(300);
  CellActivity act = cell.activity();
  for (int t = 0; t < 300; ++t) {
    ASSERT_EQ(act.nextRelevantChange(0, t), t + 1 < 300 ? t + 1 : 300) << "frame " << t;
    act.seek(t);
    ASSERT_EQ(int(act.stateOf(0).next), t + 1 < 300 ? t + 1 : 300) << "frame " << t;
  }
}

// A cell that changes at every frame, at the masks' limit (24 frames: masks) and one past it
// (lists): its next change after every frame, and its state at every cursor, lazily and not.
TEST(CellActivity, ACellChangingAtEveryFrameAtTheMasksLimitKeepsEveryChange) {
  for (const int nf : {CellActivity::kMaskFrames, CellActivity::kMaskFrames + 1}) {
    AlternatingCell cell(nf);
    CellActivity act = cell.activity();
    ASSERT_EQ(act.eventMasks, nf <= CellActivity::kMaskFrames) << nf << " frames";
    std::vector<int> all;
    act.relevantChangesIn(0, 0, nf - 1, all);
    ASSERT_EQ(int(all.size()), nf - 1) << nf << " frames";
    for (int t = 0; t < nf; ++t) {
      const int expected = t + 1 < nf ? t + 1 : nf;
      ASSERT_EQ(act.nextRelevantChange(0, t), expected) << nf << " frames, frame " << t;
      act.seek(t, t % 3 != 0);
      ASSERT_EQ(act.nextOf(0, act.stateOf(0)), expected) << nf << " frames, frame " << t;
      ASSERT_EQ(int(act.stateOf(0).lastActive), nf - 1) << nf << " frames";
      std::vector<int> between;
      act.relevantChangesIn(0, t, std::min(t + 2, nf - 1), between);
      ASSERT_EQ(int(between.size()), std::min(t + 2, nf - 1) - t) << nf << " frames, frame " << t;
    }
  }
}

TEST(CellActivity, ChangesAmongNonSelectedValuesAreIrrelevant) {
  std::vector<Volume> frames;
  for (double x : {30.0, 40.0, 200.0}) {
    Volume v(Dims{2, 1, 1}, VoxelType::UInt8);
    v.set(0, x);
    v.set(1, 35);
    frames.push_back(v);
  }
  TransferFunction tf;
  tf.emptyThreshold = 1;
  tf.opacity = {{0, 0.5}, {255, 0.5}};
  tf.selection = {{100, 255}};
  Trl trl = Trl::build(Sequence::fromFrames("s", frames), tf);
  const CellActivity act = CellActivity::build(trl, Classifier(tf, 1.0, {0, 255}, 256));
  EXPECT_EQ(act.nextRelevantChange(0, 0), 2);  // 30 -> 40 changes nothing that is shown
  EXPECT_EQ(int(act.stateOf(0).lastActive), 2);
}

// The cursor moved in any order gives what a cursor moved straight there gives.
TEST(CellActivity, SeeksInAnyOrderMatchAFreshCursor) {
  for (unsigned seed = 1; seed <= 60; ++seed) {
    const auto scene = scenes::makeRandomScene(seed);
    Trl trl = Trl::build(scene.sequence, scene.tf);
    const Classifier cl = Classifier::forVoxels(scene.tf, scene.settings.step_mm, scene.sequence.type(), scene.sequence.valueRange());
    CellActivity act = CellActivity::build(trl, cl, nullptr, 0, 1 + int(seed % 3), 0, kEventStores[seed % 2]);
    const int nf = trl.frames();
    std::uint32_t state = seed * 2246822519u;
    for (int step = 0; step < 12; ++step) {
      state = state * 1664525u + 1013904223u;
      const int t = int((state >> 8) % std::uint32_t(nf));
      act.seek(t);
      CellActivity fresh = act;
      fresh.cursor = -1;
      fresh.seek(t);
      for (std::size_t c = 0; c < act.cells.count(); ++c) {
        if (act.everActive(c))
          ASSERT_EQ(act.stateOf(c).next, fresh.stateOf(c).next) << "seed " << seed << " frame " << t << " cell " << c;
        ASSERT_EQ(act.live(c), fresh.live(c)) << "seed " << seed << " frame " << t << " cell " << c;
      }
    }
  }
}

// A step clears the live bits of the cells last active before it, word chunks on the threads: with
// many chunks of dying cells (about 10^5 cells die at frame 1), every cell's bit is its
// definition (active at some frame >= the cursor), for any thread count and any seek order.
TEST(CellActivity, LiveBitsOfManyDyingCellsFollowTheirLastActiveFrame) {
  constexpr int kFrames = 4;
  const Dims d{128, 128, 30};
  std::vector<Volume> frames;
  std::uint32_t state = 12345u;
  for (int t = 0; t < kFrames; ++t) {
    Volume v(d, VoxelType::UInt8);
    for (int k = 0; k < d.z - 7 * t; ++k)  // the slab thins by 7 planes a frame
      for (int j = 0; j < d.y; ++j)
        for (int i = 0; i < d.x; ++i) {
          state = state * 1664525u + 1013904223u;
          v.set(i, j, k, (state >> 24) % 4 == 0 ? 0.0 : double(100 + (state >> 16) % 100));
        }
    frames.push_back(v);
  }
  TransferFunction tf;
  tf.emptyThreshold = 1;
  tf.opacity = {{0, 0.0}, {1, 0.5}, {255, 0.5}};
  for (int threads : {1, 2, 3}) {
    Trl trl = Trl::build(Sequence::fromFrames("slab", frames), tf);
    CellActivity act = CellActivity::build(trl, Classifier(tf, 1.0, {0, 255}, 256), nullptr, 0, threads);
    std::size_t dying = 0;  // last active at frame 0: dead at frame 1
    for (std::size_t c = 0; c < act.cells.count(); ++c) dying += act.everActive(c) && act.stateOf(c).lastActive == 0;
    ASSERT_GT(dying, std::size_t(1) << 16) << "cells dying at frame 1: many word chunks of them";
    for (const int t : {1, 2, 3, 0, 3, 2, 3}) {
      act.seek(t, t % 2 == 1);
      for (std::size_t c = 0; c < act.cells.count(); ++c)
        ASSERT_EQ(act.live(c), act.activeFrom(c, t)) << threads << " threads, frame " << t << ", cell " << c;
    }
  }
}

// The same activity for any thread count.
TEST(CellActivity, BuildDoesNotDependOnTheThreadCount) {
  for (unsigned seed = 1; seed <= 40; ++seed) {
    const auto scene = scenes::makeRandomScene(seed);
    Trl trl = Trl::build(scene.sequence, scene.tf);
    const Classifier cl = Classifier::forVoxels(scene.tf, scene.settings.step_mm, scene.sequence.type(), scene.sequence.valueRange());
    const CellActivity::Events events = kEventStores[seed % 2];
    const CellActivity one = CellActivity::build(trl, cl, nullptr, 0, 1, 0, events),
                       three = CellActivity::build(trl, cl, nullptr, 0, 3, 0, events);
    ASSERT_EQ(one.eventBits, three.eventBits) << "seed " << seed;
    ASSERT_EQ(one.eventStart, three.eventStart) << "seed " << seed;
    ASSERT_EQ(one.eventFrame8, three.eventFrame8) << "seed " << seed;
    ASSERT_EQ(one.eventFrame16, three.eventFrame16) << "seed " << seed;
    ASSERT_EQ(one.everActiveBits, three.everActiveBits) << "seed " << seed;
    for (std::size_t c = 0; c < one.cells.count(); ++c)
      if (one.everActive(c)) ASSERT_EQ(one.stateOf(c).lastActive, three.stateOf(c).lastActive);
  }
}

// SL1's box against its definition: around the voxels non-empty (not below the threshold) at some
// frame, for thresholds at, between and beyond the voxel values, of every voxel type.
TEST(TemporalSummary, NonEmptyBoxSurroundsTheVoxelsNonEmptyAtSomeFrame) {
  for (unsigned seed = 1; seed <= 80; ++seed) {
    const auto scene = scenes::makeRandomScene(seed);
    const Sequence& seq = scene.sequence;
    const Dims d = seq.dims();
    for (const double threshold : {scene.tf.emptyThreshold, 0.0, -1.0, 0.5, 1.0, 37.25, 70000.0, 1e30}) {
      glm::ivec3 lo(INT_MAX), hi(INT_MIN);
      for (int f = 0; f < seq.frameCount(); ++f) {
        const Volume v = seq.frame(f);
        for (int k = 0; k < d.z; ++k)
          for (int j = 0; j < d.y; ++j)
            for (int i = 0; i < d.x; ++i)
              if (!(v.get(d.linear(i, j, k)) < threshold)) {
                lo = glm::min(lo, glm::ivec3(i, j, k));
                hi = glm::max(hi, glm::ivec3(i, j, k));
              }
      }
      const TemporalSummary s = TemporalSummary::scan(seq, threshold, nullptr, 2);
      ASSERT_EQ(s.nonEmptyBox.has_value(), lo.x <= hi.x) << "seed " << seed << " threshold " << threshold;
      if (!s.nonEmptyBox) continue;
      const Box grid = gridBox(d);
      const Box expected = sampleBoxAround(Box{glm::dvec3(lo), glm::dvec3(hi)}, grid.lo, grid.hi);
      EXPECT_EQ(s.nonEmptyBox->lo, expected.lo) << "seed " << seed << " threshold " << threshold;
      EXPECT_EQ(s.nonEmptyBox->hi, expected.hi) << "seed " << seed << " threshold " << threshold;
    }
  }
}

// BF-SL1's box from the TRL's encoder (no region): scan's box of the decoded frames and of the raw
// ones, lossless and lossy, whole and in time spans.
TEST(TemporalSummary, TrlBoxIsTheScansBoxOfDecodedAndRawFrames) {
  int boxes = 0, none = 0, lossy = 0;
  for (unsigned seed = 1; seed <= 60; ++seed) {
    const auto scene = scenes::makeRandomScene(seed);
    const Sequence& raw = scene.sequence;
    const double tolerance = seed % 3 == 0 ? 0.0 : 3.0 + seed % 7;
    const int span = seed % 4 == 0 ? 1 + int(seed / 4) % std::max(1, raw.frameCount() - 1) : 0;
    for (const double threshold : {scene.tf.emptyThreshold, 0.0, 37.25, 1e30}) {
      TransferFunction tf = scene.tf;
      tf.emptyThreshold = threshold;
      const ModalityData data = makeModalityData(raw, tf, tolerance, nullptr, span);
      lossy += data.trl->stats().maxDecodeError > 0 ? 1 : 0;
      const TemporalSummary fromTrl = TemporalSummary::ofTrl(*data.trl);
      const std::string what = "seed " + std::to_string(seed) + " threshold " + std::to_string(threshold);
      for (const Sequence* seq : {&data.decoded, &raw}) {
        const TemporalSummary scanned = TemporalSummary::scan(*seq, threshold, nullptr, 2);
        ASSERT_EQ(fromTrl.nonEmptyBox.has_value(), scanned.nonEmptyBox.has_value()) << what;
        if (!scanned.nonEmptyBox) continue;
        EXPECT_EQ(fromTrl.nonEmptyBox->lo, scanned.nonEmptyBox->lo) << what;
        EXPECT_EQ(fromTrl.nonEmptyBox->hi, scanned.nonEmptyBox->hi) << what;
      }
      (fromTrl.nonEmptyBox ? boxes : none) += 1;
    }
  }
  EXPECT_GT(boxes, 60);
  EXPECT_GT(none, 10);
  EXPECT_GT(lossy, 5);  // stale decoded values among the scenes
}

// One voxel exactly at the threshold is non-empty; just above it, nothing is.
TEST(TemporalSummary, AVoxelAtTheThresholdIsNonEmpty) {
  for (const VoxelType type : {VoxelType::UInt8, VoxelType::UInt16, VoxelType::Float32}) {
    Volume v(Dims{70, 4, 3}, type);
    v.set(66, 2, 1, 7.0);
    const Sequence seq = Sequence::fromFrames("one", {v});
    for (const double threshold : {6.5, 7.0}) {
      const TemporalSummary s = TemporalSummary::scan(seq, threshold, nullptr, 1);
      ASSERT_TRUE(s.nonEmptyBox.has_value()) << toString(type) << " threshold " << threshold;
      EXPECT_LE(s.nonEmptyBox->lo.x, 66.0);
      EXPECT_GE(s.nonEmptyBox->hi.x, 66.0);
      EXPECT_GT(s.nonEmptyBox->lo.x, 60.0);
    }
    EXPECT_FALSE(TemporalSummary::scan(seq, 7.25, nullptr, 1).nonEmptyBox.has_value()) << toString(type);
  }
}
