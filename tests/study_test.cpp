#include <gtest/gtest.h>

#include <fstream>

#include "json_object.h"
#include "study.h"

using namespace tvcast;
using nlohmann::json;

namespace {
json minimal() {
  return json::parse(R"({"modalities": [{"kind": "SPECT", "source": {"phantom": "fireball"}}]})");
}

std::string errorOf(const json& j) {
  try {
    Study::parse(j, "studies/test.json");
  } catch (const InputError& e) {
    return e.what();
  }
  return "";
}
}  // namespace

TEST(Study, MinimalStudyTakesDefaults) {
  const Study s = Study::parse(minimal(), "studies/test.json");
  EXPECT_EQ(s.name, "test");
  EXPECT_EQ(s.width, 800);
  EXPECT_EQ(s.height, 800);
  EXPECT_EQ(s.render.method, Method::BfSl1);
  ASSERT_EQ(s.modalities.size(), 1u);
  EXPECT_EQ(s.modalities[0].kind, ModalityKind::SPECT);
  EXPECT_EQ(s.modalities[0].sourcePath, "/modalities/0/source");
}

TEST(Study, RelativePathsResolveAgainstTheStudyFile) {
  const Study s = Study::parse(minimal(), "/data/studies/test.json");
  EXPECT_EQ(s.resolve("mr.nii.gz"), std::filesystem::path("/data/studies/mr.nii.gz"));
  EXPECT_EQ(s.resolve("/abs/x.nii"), std::filesystem::path("/abs/x.nii"));
}

TEST(Study, UnknownKeyNamesItsPath) {
  json j = minimal();
  j["render"] = {{"stepmm", 1.0}};
  EXPECT_EQ(errorOf(j), "studies/test.json: /render/stepmm: unknown key");
  j = minimal();
  j["modalities"][0]["transfer_function"] = {{"opacityy", json::array()}};
  EXPECT_EQ(errorOf(j), "studies/test.json: /modalities/0/transfer_function/opacityy: unknown key");
}

TEST(Study, WrongTypesAndRangesNameTheirPath) {
  json j = minimal();
  j["render"] = {{"step_mm", "fine"}};
  EXPECT_NE(errorOf(j).find("/render/step_mm: expected a number, got string"), std::string::npos);
  j["render"] = {{"step_mm", -1}};
  EXPECT_NE(errorOf(j).find("/render/step_mm: value -1 is out of range"), std::string::npos);
  j["render"] = {{"width", 100000}};
  EXPECT_NE(errorOf(j).find("/render/width"), std::string::npos);
  j["render"] = {{"method", "fast"}};
  EXPECT_NE(errorOf(j).find("/render/method: unknown value 'fast'"), std::string::npos);
  j = minimal();
  j["modalities"][0]["transfer_function"] = {{"opacity", {{0, 0.5}, {10, 1.5}}}};
  EXPECT_NE(errorOf(j).find("/modalities/0/transfer_function/opacity/1: opacity must be in [0, 1]"), std::string::npos);
  j["modalities"][0]["transfer_function"] = {{"selection", {{10, 5}}}};
  EXPECT_NE(errorOf(j).find("/modalities/0/transfer_function/selection/0"), std::string::npos);
  j = minimal();
  j["camera"] = {{"eye", {1, 2}}};
  EXPECT_NE(errorOf(j).find("/camera/eye: expected an array of 3 numbers"), std::string::npos);
}

TEST(Study, MissingPartsAreErrors) {
  EXPECT_NE(errorOf(json::object()).find("/modalities: missing"), std::string::npos);
  EXPECT_NE(errorOf(json::parse(R"({"modalities": []})")).find("non-empty"), std::string::npos);
  EXPECT_NE(errorOf(json::parse(R"({"modalities": [{"source": {}}]})")).find("/modalities/0/kind: missing"),
            std::string::npos);
  EXPECT_NE(errorOf(json::parse(R"([1, 2])")).find("expected an object"), std::string::npos);
}

TEST(Study, LoadReportsUnreadableAndInvalidFiles) {
  EXPECT_THROW(Study::load("/nonexistent/study.json"), InputError);
  const auto tmp = std::filesystem::temp_directory_path() / "tvcast_bad_study.json";
  {
    std::ofstream(tmp) << "{ \"modalities\": [ ";
  }
  try {
    Study::load(tmp);
    FAIL();
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("not valid JSON"), std::string::npos);
  }
  std::filesystem::remove(tmp);
}

TEST(Study, FittedCameraSeesTheWholeBox) {
  CameraSpec spec;
  const Camera c = fitCamera(spec, glm::dvec3(-50), glm::dvec3(50), 100, 100);
  EXPECT_NEAR(glm::length(c.center), 0.0, 1e-12);
  // Anterior in LPS: the eye is at -y.
  EXPECT_LT(c.eye.y, -86.0);
  // The box's bounding sphere fits in the field of view.
  const double r = 50 * std::sqrt(3.0);
  EXPECT_GE(std::asin(r / glm::length(c.eye - c.center)), 0);
  EXPECT_LE(std::asin(r / glm::length(c.eye - c.center)), glm::radians(15.0));
}
