#include <gtest/gtest.h>

#include "classify/colormap.h"
#include "modality_presets.h"

using namespace tvcast;

TEST(ModalityPresets, EveryKindHasATransferFunctionOverItsRange) {
  const ValueRange r{100, 1100};
  for (const auto& name : modalityKindNames()) {
    const auto kind = parseModalityKind(name);
    ASSERT_TRUE(kind) << name;
    const TransferFunction tf = presetTransferFunction(*kind, r);
    EXPECT_TRUE(Colormap::named(tf.colormap)) << name;
    EXPECT_GT(tf.emptyThreshold, r.lo) << name;
    EXPECT_LT(tf.emptyThreshold, r.hi) << name;
    EXPECT_EQ(tf.opacityAt(tf.emptyThreshold), 0.0) << name;
    EXPECT_GT(tf.opacityAt(r.hi), 0.0) << name;
    EXPECT_EQ(tf.colormapRange, r) << name;
  }
  EXPECT_EQ(presetTransferFunction(ModalityKind::PET, r).colormap, "rainbow");
  EXPECT_EQ(presetTransferFunction(ModalityKind::MR, r).colormap, "grey");
  EXPECT_FALSE(parseModalityKind("XR"));
}

// Anatomy is read as a lit surface, emission (uptake, activation) as a glow.
TEST(ModalityPresets, AnatomyIsShadedAndEmissionIsNot) {
  const ValueRange r{0, 255};
  EXPECT_TRUE(presetTransferFunction(ModalityKind::MR, r).shading);
  EXPECT_TRUE(presetTransferFunction(ModalityKind::CT, r).shading);
  for (ModalityKind k : {ModalityKind::SPECT, ModalityKind::PET, ModalityKind::fMRI})
    EXPECT_FALSE(presetTransferFunction(k, r).usesGradient());
}
