#include <gtest/gtest.h>

#include "atlas_labels.h"
#include "nifti_loader.h"
#include "test_data.h"
#include "tracer_simulator.h"

using namespace tvcast;

namespace {
const Volume& atlas() {
  static const Volume v = loadNifti(testdata::aal(), std::size_t(8) << 30).frame(0);
  return v;
}
const AtlasLabels& labels() {
  static const AtlasLabels l = AtlasLabels::read(testdata::require("/usr/share/mricron/templates/aal.nii.txt", "mricron-data"));
  return l;
}
// Mean counts of the simulated voxels whose centre falls in the atlas regions matching `pattern`.
double regionMean(const Sequence& s, int frame, const std::string& pattern) {
  const Volume v = s.frame(frame);
  const auto wanted = labels().matching(pattern);
  const glm::dmat4 atlasFromSim = atlas().indexFromWorld() * s.worldFromIndex();
  double sum = 0;
  int n = 0;
  const Dims d = s.dims();
  for (int k = 0; k < d.z; ++k)
    for (int j = 0; j < d.y; ++j)
      for (int i = 0; i < d.x; ++i) {
        const glm::dvec3 a(atlasFromSim * glm::dvec4(i, j, k, 1));
        const glm::ivec3 ai(glm::round(a));
        const Dims ad = atlas().dims();
        if (ai.x < 0 || ai.y < 0 || ai.z < 0 || ai.x >= ad.x || ai.y >= ad.y || ai.z >= ad.z) continue;
        const int label = int(atlas().get(ai.x, ai.y, ai.z));
        if (std::find(wanted.begin(), wanted.end(), label) == wanted.end()) continue;
        sum += v.get(i, j, k);
        ++n;
      }
  return n ? sum / n : 0.0;
}
}  // namespace

TEST(AtlasLabels, AalNamesAndHemispheres) {
  EXPECT_EQ(labels().names.size(), 116u);
  EXPECT_EQ(labels().names.at(1), "Precentral_L");
  EXPECT_EQ(labels().matching("*_L").size(), 54u);
  EXPECT_EQ(labels().matching("Temporal_Sup_?"), (std::vector<int>{81, 82}));
  EXPECT_TRUE(globMatch("Temporal_*_L", "Temporal_Pole_Mid_L"));
  EXPECT_FALSE(globMatch("Temporal_*_L", "Temporal_Pole_Mid_R"));
}

TEST(TracerSimulator, SimulatedSpectHasItsLesionTimingAndGrid) {
  TracerSimulation sim;
  sim.size = 40;
  sim.spacing_mm = 5.0;
  sim.frames = 6;
  const Sequence s = sim.run(atlas(), labels());
  EXPECT_EQ(s.dims(), (Dims{40, 40, 40}));
  EXPECT_EQ(s.frameCount(), 6);
  EXPECT_EQ(s.type(), VoxelType::UInt16);
  // Unequal frame durations, as a dynamic acquisition.
  EXPECT_DOUBLE_EQ(s.timing()[0].duration_s, 30.0);
  EXPECT_DOUBLE_EQ(s.timing()[5].duration_s, 120.0);
  // Non-aligned: the grid is rotated against the atlas.
  const glm::dmat4& w = s.worldFromIndex();
  EXPECT_GT(std::abs(w[0][1]) + std::abs(w[1][0]), 0.1);
  // Uptake: the activity rises from the first frame.
  EXPECT_GT(regionMean(s, 3, "Frontal_Sup_?"), 1.5 * regionMean(s, 0, "Frontal_Sup_?"));
  // The lesion: left temporal uptake well below the right.
  EXPECT_LT(regionMean(s, 5, "Temporal_Mid_L"), 0.8 * regionMean(s, 5, "Temporal_Mid_R"));
  // Outside the head: nothing.
  EXPECT_EQ(s.frame(5).get(0, 0, 0), 0.0);
}

// The focus rises and fades: low while the tracer comes in, brighter than the cortex around its
// peak (300 s), back down by the end.
TEST(TracerSimulator, TheFocusRisesAndFades) {
  TracerSimulation sim;
  sim.size = 40;
  sim.spacing_mm = 5.0;
  const Sequence s = sim.run(atlas(), labels());  // 12 frames: 4 x 30 s, 4 x 60 s, 4 x 120 s
  const double early = regionMean(s, 1, "Temporal_Pole_Sup_L"), peak = regionMean(s, 6, "Temporal_Pole_Sup_L");
  const double late = regionMean(s, 11, "Temporal_Pole_Sup_L");
  EXPECT_GT(peak, 2.0 * early);
  EXPECT_GT(peak, 1.5 * late);
  EXPECT_GT(peak, 1.2 * regionMean(s, 6, "Temporal_Pole_Sup_R"));
  EXPECT_LT(late, 1.1 * regionMean(s, 11, "Temporal_Pole_Sup_R"));
  sim.focus.clear();
  const Sequence none = sim.run(atlas(), labels());
  EXPECT_LT(regionMean(none, 6, "Temporal_Pole_Sup_L"), regionMean(none, 6, "Temporal_Pole_Sup_R"));
}

TEST(TracerSimulator, NoiseIsSeededAndPoisson) {
  TracerSimulation sim;
  sim.size = 24;
  sim.spacing_mm = 8.0;
  sim.frames = 2;
  sim.noise = true;
  sim.seed = 3;
  const Sequence a = sim.run(atlas(), labels()), b = sim.run(atlas(), labels());
  EXPECT_TRUE(a.frame(1).storage() == b.frame(1).storage());  // same seed, same counts
  sim.seed = 4;
  const Sequence c = sim.run(atlas(), labels());
  EXPECT_FALSE(a.frame(1).storage() == c.frame(1).storage());
  sim.noise = false;
  const Sequence clean = sim.run(atlas(), labels());
  // Poisson noise keeps the mean: compare the totals.
  double noisy = 0, mean = 0;
  for (std::size_t i = 0; i < clean.dims().count(); ++i) {
    noisy += a.frame(1).get(i);
    mean += clean.frame(1).get(i);
  }
  EXPECT_NEAR(noisy / mean, 1.0, 0.02);
}

TEST(TracerSimulator, WritesNiftiWithBidsSidecar) {
  TracerSimulation sim;
  sim.size = 16;
  sim.spacing_mm = 12.0;
  sim.frames = 4;
  const auto p = std::filesystem::temp_directory_path() / "tvcast_sim" / "spect.nii.gz";
  writeSimulation(p, sim, atlas(), labels());
  const Sequence s = loadNifti(p, std::size_t(1) << 30);
  EXPECT_EQ(s.frameCount(), 4);
  EXPECT_DOUBLE_EQ(s.timing()[2].start_s, 60.0);  // from the sidecar
  EXPECT_TRUE(std::filesystem::exists(p.parent_path() / "spect.json"));
  std::filesystem::remove_all(p.parent_path());
}
