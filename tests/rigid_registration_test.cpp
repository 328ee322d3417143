#include <gtest/gtest.h>

#include <glm/gtc/matrix_transform.hpp>

#include "nifti_loader.h"
#include "rigid_registration.h"
#include "test_data.h"

using namespace tvcast;

namespace {
// Largest distance, over the corners of the brain's box, between where two transforms send them.
double maxCornerError(const glm::dmat4& a, const glm::dmat4& b, const glm::dvec3& lo, const glm::dvec3& hi) {
  double e = 0;
  for (int c = 0; c < 8; ++c) {
    const glm::dvec4 p((c & 1) ? hi.x : lo.x, (c & 2) ? hi.y : lo.y, (c & 4) ? hi.z : lo.z, 1.0);
    e = std::max(e, glm::length(glm::dvec3(a * p) - glm::dvec3(b * p)));
  }
  return e;
}
// Every other voxel on each axis: the same brain on a grid of twice the spacing.
Volume everyOther(const Volume& v) {
  const Dims d = v.dims();
  const glm::dmat4 worldFromIndex = v.worldFromIndex() * glm::scale(glm::dmat4(1.0), glm::dvec3(2.0));
  Volume half({(d.x + 1) / 2, (d.y + 1) / 2, (d.z + 1) / 2}, v.type(), worldFromIndex);
  for (int k = 0; k < half.dims().z; ++k)
    for (int j = 0; j < half.dims().y; ++j)
      for (int i = 0; i < half.dims().x; ++i) half.set(i, j, k, v.get(2 * i, 2 * j, 2 * k));
  return half;
}
double rotationAngleDeg(const glm::dmat4& m) {
  const glm::dmat3 r(m);
  return glm::degrees(std::acos(std::clamp((r[0][0] + r[1][1] + r[2][2] - 1.0) / 2.0, -1.0, 1.0)));
}
}  // namespace

// ch2bet moved by a known rigid transform (8 degrees, 10 mm): registration gives it back.
TEST(RigidRegistration, RecoversAKnownRigidTransformOfCh2bet) {
  const Volume fixed = loadNifti(testdata::ch2bet(), std::size_t(8) << 30).frame(0);
  const Dims d = fixed.dims();
  const glm::dvec3 centre(fixed.worldFromIndex() * glm::dvec4((d.x - 1) / 2.0, (d.y - 1) / 2.0, (d.z - 1) / 2.0, 1));
  glm::dmat4 truth = glm::translate(glm::dmat4(1.0), centre + glm::dvec3(6.0, -8.0, 0.0));  // 10 mm
  truth = glm::rotate(truth, glm::radians(8.0), glm::normalize(glm::dvec3(0.2, 0.3, 1.0)));
  truth = glm::translate(truth, -centre);
  // The moving image: the same voxels, placed by truth: fixed point x holds what moving point truth*x holds.
  Volume moving = fixed;
  moving.setWorldFromIndex(truth * fixed.worldFromIndex());
  RegistrationOptions o;
  o.levels = 2;
  const RegistrationResult r = registerVolumes(fixed, moving, o);
  const glm::dvec3 lo(-70, -70, -45), hi(70, 104, 85);  // the brain's extent in LPS mm (MNI RAS y -104..70)
  EXPECT_LT(maxCornerError(r.fixedToMoving, truth, lo, hi), 1.0);
  EXPECT_LT(rotationAngleDeg(glm::inverse(truth) * r.fixedToMoving), 1.0);
  EXPECT_LT(r.metricAfter, r.metricBefore);  // mutual information improved (ITK's sign: lower is better)
}

// The transform is the same, to the bit, whatever ITK's thread count: the metric sums in one work
// unit (with more, its try-lock accumulation made the sums depend on scheduling).
TEST(RigidRegistration, TheTransformDoesNotDependOnItkThreads) {
  const Volume fixed = everyOther(loadNifti(testdata::ch2bet(), std::size_t(8) << 30).frame(0));
  Volume moving = fixed;
  moving.setWorldFromIndex(glm::translate(glm::dmat4(1.0), glm::dvec3(4.0, -3.0, 2.0)) * fixed.worldFromIndex());
  RegistrationOptions o;
  o.levels = 1;
  o.iterations = 12;
  o.threads = 1;
  const RegistrationResult one = registerVolumes(fixed, moving, o);
  for (int threads : {3, 4}) {
    o.threads = threads;
    const RegistrationResult r = registerVolumes(fixed, moving, o);
    for (int c = 0; c < 4; ++c)
      for (int row = 0; row < 3; ++row)
        EXPECT_EQ(r.fixedToMoving[c][row], one.fixedToMoving[c][row]) << threads << " threads";
    EXPECT_EQ(r.metricAfter, one.metricAfter) << threads << " threads";
    EXPECT_EQ(r.iterations, one.iterations) << threads << " threads";
  }
}
