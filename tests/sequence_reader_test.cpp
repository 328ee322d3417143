#include <gtest/gtest.h>

#include <memory>
#include <string>
#include <vector>

#include <glm/gtc/matrix_transform.hpp>

#include "core/sequence_reader.h"
#include "phantoms.h"
#include "random_scene.h"
#include "trl/trl.h"

using namespace tvcast;

namespace {

// Voxel for voxel, with the same dims and type.
void expectSameVoxels(const Volume& got, const Volume& want, const std::string& where) {
  ASSERT_TRUE(got.dims() == want.dims()) << where;
  ASSERT_EQ(got.type(), want.type()) << where;
  for (std::size_t v = 0; v < want.dims().count(); ++v) ASSERT_EQ(got.get(v), want.get(v)) << where << " voxel " << v;
}

std::vector<Volume> decodedFrames(const Trl& trl) {
  std::vector<Volume> dec;
  for (int t = 0; t < trl.frames(); ++t) dec.push_back(trl.decode(t));
  return dec;
}

}  // namespace

// A reader of a TRL's decoded frames steps its own cursors: reads in any order (one frame on,
// several, back, the same again) give decodeInto's frames with the sequence's geometry, and the
// TRL's own cursors do not move.
TEST(SequenceReader, TrlStepsInAnyOrderGiveTheDecodedFrames) {
  for (unsigned seed = 1; seed <= 60; ++seed) {
    const auto scene = scenes::makeRandomScene(seed);
    const auto trl = std::make_shared<const Trl>(Trl::build(scene.sequence, scene.tf));
    const std::vector<Volume> dec = decodedFrames(*trl);
    const glm::dmat4 moved = glm::translate(glm::dmat4(1.0), glm::dvec3(3.0, -2.0, 1.5));
    const Sequence decoded = Trl::decodedSequence(trl, "s").withWorldFromIndex(moved);
    ASSERT_NE(decoded.makeStepper(), nullptr);
    SequenceReader reader(decoded);
    const int nf = trl->frames();
    std::uint32_t state = seed * 2654435761u;
    int t = 0;
    for (int step = 0; step < 16; ++step) {
      state = state * 1664525u + 1013904223u;
      const std::uint32_t r = state >> 8;
      if (r % 3 != 0) t = std::min(nf - 1, t + 1);  // mostly one frame on, as an animation reads
      else t = int(r / 3 % std::uint32_t(nf));
      const Volume& v = reader.read(t);
      ASSERT_EQ(reader.held(), t);
      expectSameVoxels(v, dec[std::size_t(t)], "seed " + std::to_string(seed) + " frame " + std::to_string(t));
      ASSERT_EQ(v.worldFromIndex(), moved);
    }
    EXPECT_EQ(trl->cursorFrame(), 0);
  }
}

// On a grid of several word chunks the steps run on the threads: any thread count reads every
// frame, in order, as decoded.
TEST(SequenceReader, ThreadsStepTheDecodedFrames) {
  const Sequence s = makeNoise(Dims{90, 61, 61}, 6, 0.3, 0.4, 7, glm::dvec3(1.0));
  TransferFunction tf;
  tf.emptyThreshold = 100;
  for (int threads : {1, 2, 3}) {
    const auto trl = std::make_shared<const Trl>(Trl::build(s, tf, 0.0, nullptr, 0, threads));
    const std::vector<Volume> dec = decodedFrames(*trl);
    SequenceReader reader(Trl::decodedSequence(trl, "noise"));
    for (int t = 0; t < trl->frames(); ++t)
      expectSameVoxels(reader.read(t), dec[std::size_t(t)],
                       std::to_string(threads) + " threads, frame " + std::to_string(t));
  }
}

// Trl::readStepping steps only from the frame its cursors are at, and only when told the volume
// holds it: a volume said to hold another frame, or nothing, is decoded anew.
TEST(SequenceReader, TrlDecodesAnewAVolumeThatDoesNotHoldItsFrame) {
  const auto scene = scenes::makeRandomScene(7, 6);
  const Trl trl = Trl::build(scene.sequence, scene.tf);
  const std::vector<Volume> dec = decodedFrames(trl);
  TrlCursors own;
  Volume out;
  trl.readStepping(2, out, -1, own);
  expectSameVoxels(out, dec[2], "frame 2");
  EXPECT_EQ(own.frame, 2);
  Volume other = dec[4];
  trl.readStepping(5, other, 3, own);  // held 3, the cursors at 2: decoded anew
  expectSameVoxels(other, dec[5], "frame 5 from a volume of frame 4");
  out = dec[0];
  trl.readStepping(5, out, -1, own);
  expectSameVoxels(out, dec[5], "frame 5 from frame 0, held -1");
}

// Without a stepper (frames in memory, a window of a decoded sequence) a reader reads each frame
// by frameInto: the window's frame 0 is its first.
TEST(SequenceReader, ReadsSequencesWithoutAStepper) {
  const auto scene = scenes::makeRandomScene(11, 5);
  const auto trl = std::make_shared<const Trl>(Trl::build(scene.sequence, scene.tf));
  const Sequence window = Trl::decodedSequence(trl, "s").window(2, 4);
  EXPECT_EQ(window.makeStepper(), nullptr);
  SequenceReader fromWindow(window), fromFrames(scene.sequence);
  for (int f : {0, 1, 2, 1, 0}) {
    expectSameVoxels(fromWindow.read(f), trl->decode(2 + f), "window frame " + std::to_string(f));
    expectSameVoxels(fromFrames.read(f), scene.sequence.frame(f), "frame " + std::to_string(f));
  }
  EXPECT_THROW(fromWindow.read(3), std::out_of_range);
  EXPECT_EQ(fromWindow.held(), 0);  // a read refused leaves the frame held
}
