#include <gtest/gtest.h>

#include <fstream>

#include "core/json_object.h"
#include "study_loader.h"
#include "test_data.h"
#include "transform_io.h"

using namespace tvcast;
using nlohmann::json;

namespace {
Study studyOf(const std::string& text, const std::filesystem::path& file = "/tmp/tvcast-loader-test.json") {
  return Study::parse(json::parse(text), file);
}
constexpr const char* kTwo = R"({"modalities": [
  {"name": "a", "kind": "SPECT", "source": {"phantom": "fireball", "size": 8, "frames": 2}},
  {"name": "b", "kind": "SPECT", "source": {"phantom": "fireball", "size": 8, "frames": 2}, "transform": %s}]})";

std::string withTransform(const std::string& t) {
  std::string s = kTwo;
  s.replace(s.find("%s"), 2, t);
  return s;
}
}  // namespace

TEST(StudyLoader, AMatrixTransformMovesTheModalityIntoTheWorld) {
  // ITK's convention: the matrix maps world points to the modality's points, here x_mod = x_world + 5.
  const LoadedStudy d = loadStudy(studyOf(withTransform(R"({"matrix": [[1,0,0,5],[0,1,0,0],[0,0,1,0],[0,0,0,1]]})")));
  const glm::dvec3 a(d.sequences[0].worldFromIndex()[3]), b(d.sequences[1].worldFromIndex()[3]);
  EXPECT_NEAR(b.x - a.x, -5.0, 1e-12);
  const LoadedStudy inv =
      loadStudy(studyOf(withTransform(R"({"matrix": [[1,0,0,5],[0,1,0,0],[0,0,1,0],[0,0,0,1]], "invert": true})")));
  EXPECT_NEAR(glm::dvec3(inv.sequences[1].worldFromIndex()[3]).x - a.x, 5.0, 1e-12);
}

TEST(StudyLoader, ATransformFileAsRegisterWritesItIsApplied) {
  const std::filesystem::path tfm = std::filesystem::temp_directory_path() / "tvcast-loader-test.tfm";
  glm::dmat4 m(1.0);
  m[3] = glm::dvec4(0, -3, 0, 1);
  writeTransformFile(tfm, m);
  const LoadedStudy d = loadStudy(studyOf(withTransform("{\"file\": \"" + tfm.string() + "\"}")));
  EXPECT_NEAR(glm::dvec3(d.sequences[1].worldFromIndex()[3]).y - glm::dvec3(d.sequences[0].worldFromIndex()[3]).y, 3.0, 1e-9);
  std::filesystem::remove(tfm);
}

TEST(StudyLoader, AMissingTransformFileNamesTheFileAndPath) {
  const std::string e = testdata::errorOf([] { loadStudy(studyOf(withTransform(R"({"file": "/nonexistent/t.tfm"})"))); });
  EXPECT_NE(e.find("/tmp/tvcast-loader-test.json: /modalities/1/transform/file"), std::string::npos) << e;
  EXPECT_NE(e.find("/nonexistent/t.tfm"), std::string::npos) << e;
}

TEST(StudyLoader, AtlasRegionsResolveLabelNames) {
  const std::string aal = testdata::aal().string(), names = "/usr/share/mricron/templates/aal.nii.txt";
  std::string s = R"({"modalities": [{"name": "a", "kind": "SPECT", "source": {"phantom": "fireball", "size": 8}}],
    "regions": [{"region": {"labels": {"atlas": "ATLAS", "names": "NAMES", "match": ["Frontal_Sup_L"]}}}]})";
  s.replace(s.find("ATLAS"), 5, aal);
  s.replace(s.find("NAMES"), 5, names);
  const LoadedStudy d = loadStudy(studyOf(s));
  ASSERT_TRUE(d.regions[0]);
  EXPECT_TRUE(d.regions[0]->contains({20, -30, 50}));    // MNI (-20, 30, 50) in LPS: the left superior frontal gyrus
  EXPECT_FALSE(d.regions[0]->contains({-20, -30, 50}));  // its right twin
  std::string bad = s;
  bad.replace(bad.find("Frontal_Sup_L"), 13, "Nowhere_*");
  const std::string e = testdata::errorOf([&] { loadStudy(studyOf(bad)); });
  EXPECT_NE(e.find("/regions/0/region: no label of " + names + " matches 'Nowhere_*'"), std::string::npos) << e;
}

TEST(StudyLoader, GeometryThatCannotPlaceAModalityIsRefusedByPath) {
  for (const char* m : {R"({"matrix": [[1e300,0,0,0],[0,1e300,0,0],[0,0,1e300,0],[0,0,0,1]]})",
                        R"({"matrix": [[1e-9,0,0,0],[0,1,0,0],[0,0,1,0],[0,0,0,1]]})",
                        R"({"matrix": [[1,0,0,1e9],[0,1,0,0],[0,0,1,0],[0,0,0,1]]})"}) {
    const std::string e = testdata::errorOf([&] { loadStudy(studyOf(withTransform(m))); });
    EXPECT_NE(e.find("/modalities/1/transform"), std::string::npos) << e;
  }
}

TEST(StudyLoader, MeaninglessValuesAreRefusedByPath) {
  // A transfer function change after the study's last frame (frames 0 and 1).
  std::string e = testdata::errorOf([] {
    loadStudy(studyOf(R"({"modalities": [{"kind": "SPECT", "source": {"phantom": "fireball", "size": 8, "frames": 2},
        "transfer_function_changes": [{"frame": 2, "transfer_function": {"empty_threshold": 3}}]}]})"));
  });
  EXPECT_NE(e.find("/modalities/0/transfer_function_changes/0/frame: frame 2 is past the study's last (1)"), std::string::npos) << e;
  // A camera up along the view.
  const Study s = studyOf(R"({"modalities": [{"kind": "SPECT", "source": {"phantom": "fireball", "size": 8}}],
      "camera": {"eye": [0, -100, 0], "center": [0, 0, 0], "up": [0, 2, 0]}})");
  e = testdata::errorOf([&] { fitCamera(s.camera, glm::dvec3(-10), glm::dvec3(10), 32, 32); });
  EXPECT_NE(e.find("/tmp/tvcast-loader-test.json: /camera/up: is parallel to the view direction"), std::string::npos) << e;
}
