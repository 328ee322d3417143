#include <gtest/gtest.h>

#include <fstream>

#include "core/json_object.h"
#include "study/study.h"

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

namespace {
json twoModalities() {
  return json::parse(R"({"modalities": [{"name": "mr", "kind": "MR", "source": {"phantom": "fireball"}},
                                        {"name": "spect", "kind": "SPECT", "source": {"phantom": "movingball"}}]})");
}
}  // namespace

TEST(Study, FusionRegionsAndTransformsAreRead) {
  json j = twoModalities();
  j["fusion"] = "mix";
  j["modalities"][1]["transform"] = {{"matrix", {{1, 0, 0, 5}, {0, 1, 0, 0}, {0, 0, 1, 0}, {0, 0, 0, 1}}}, {"invert", true}};
  j["regions"] = json::parse(R"([{"apply_to": ["spect"], "region": {"intersection": [
      {"plane": {"point": [0, 0, 0], "normal": [1, 0, 0]}},
      {"complement": {"box": {"center": [0, 0, 0], "size": [10, 10, 10]}}},
      {"labels": {"atlas": "aal.nii.gz", "names": "aal.txt", "match": ["*_L"]}}]}},
      {"region": {"labels": {"atlas": "/abs/aal.nii.gz", "values": [3, 4]}}}])");
  const Study s = Study::parse(j, "/d/test.json");
  EXPECT_EQ(s.fusion, FusionMode::Mix);
  ASSERT_TRUE(s.modalities[1].transform);
  EXPECT_TRUE(s.modalities[1].transform->invert);
  EXPECT_DOUBLE_EQ((*s.modalities[1].transform->matrix)[3][0], 5.0);  // glm: column 3, row 0
  ASSERT_EQ(s.regions.size(), 2u);
  EXPECT_EQ(s.regions[0].applyTo, std::vector<std::string>{"spect"});
  EXPECT_EQ(s.regions[1].applyTo, (std::vector<std::string>{"mr", "spect"}));  // default: every modality
  const RegionSpec& r = s.regions[0].region;
  EXPECT_EQ(r.kind, Region::Kind::Intersection);
  ASSERT_EQ(r.children.size(), 3u);
  EXPECT_EQ(r.children[1].kind, Region::Kind::Complement);
  EXPECT_EQ(r.children[2].atlas, std::filesystem::path("/d/aal.nii.gz"));
  EXPECT_EQ(r.children[2].match, std::vector<std::string>{"*_L"});
  EXPECT_EQ(s.regions[1].region.values, (std::vector<int>{3, 4}));
  EXPECT_FALSE(s.regions[1].region.smooth);
  j["regions"] = json::parse(R"([{"region": {"labels": {"atlas": "a.nii.gz", "values": [3], "smooth": true}}}])");
  EXPECT_TRUE(Study::parse(j, "/d/test.json").regions[0].region.smooth);
}

TEST(Study, DeeplyNestedRegionsAreRefusedByPath) {
  // 10 000 levels of complement: refused at the limit, not by running out of stack.
  std::string text = R"({"plane": {"point": [0, 0, 0], "normal": [1, 0, 0]}})";
  for (int i = 0; i < 10000; ++i) text = R"({"complement": )" + text + "}";
  json j = minimal();
  j["regions"] = json::array({{{"region", json::parse(text)}}});
  const std::string e = errorOf(j);
  EXPECT_NE(e.find("regions nest at most " + std::to_string(kMaxRegionDepth) + " deep"), std::string::npos) << e.substr(0, 200);
  EXPECT_NE(e.find("studies/test.json: /regions/0/region/complement/complement"), std::string::npos) << e.substr(0, 200);
  text = R"({"plane": {"point": [0, 0, 0], "normal": [1, 0, 0]}})";
  for (int i = 0; i + 1 < kMaxRegionDepth; ++i) text = R"({"union": [)" + text + "]}";
  j["regions"] = json::array({{{"region", json::parse(text)}}});
  EXPECT_EQ(errorOf(j), "");  // 32 levels are fine
}

TEST(Study, HemispheresAreHalfSpacesOfTheMidline) {
  json j = minimal();
  j["regions"] = json::parse(R"([{"region": {"hemisphere": "left"}}, {"region": {"hemisphere": "right"}},
                                 {"region": {"hemisphere": "right", "plane": {"point": [2, 0, 0], "normal": [-2, 0.1, 0]}}}])");
  const Study s = Study::parse(j, "studies/test.json");
  ASSERT_EQ(s.regions.size(), 3u);
  EXPECT_EQ(s.regions[0].region.kind, Region::Kind::Plane);
  EXPECT_EQ(s.regions[0].region.normal, glm::dvec3(1, 0, 0));  // LPS +x: the subject's left
  EXPECT_EQ(s.regions[1].region.normal, glm::dvec3(-1, 0, 0));
  EXPECT_EQ(s.regions[2].region.point, glm::dvec3(2, 0, 0));
  EXPECT_EQ(s.regions[2].region.normal, glm::dvec3(-2, 0.1, 0));  // the given normal, oriented to the right
  EXPECT_EQ(s.regions[2].region.path, "/regions/2/region");
  j["regions"] = json::parse(R"([{"region": {"hemisphere": "up"}}])");
  EXPECT_NE(errorOf(j).find("/regions/0/region/hemisphere"), std::string::npos) << errorOf(j);
  j["regions"] = json::parse(R"([{"region": {"hemisphere": "left", "plane": {"point": [0, 0, 0], "normal": [0, 0, 1]}}}])");
  EXPECT_NE(errorOf(j).find("/regions/0/region/plane/normal: a midline's normal must point left or right"), std::string::npos);
  j["regions"] = json::parse(R"([{"region": {"hemisphere": "left", "box": {"center": [0, 0, 0], "size": [1, 1, 1]}}}])");
  EXPECT_NE(errorOf(j).find("a region is exactly one of"), std::string::npos);
}

TEST(Study, BadFusionRegionsAndTransformsNameTheirPath) {
  json j = twoModalities();
  j["fusion"] = "blend";
  EXPECT_NE(errorOf(j).find("/fusion"), std::string::npos);
  j = twoModalities();
  j["regions"] = json::parse(R"([{"apply_to": ["ct"], "region": {"plane": {"point": [0, 0, 0], "normal": [1, 0, 0]}}}])");
  EXPECT_NE(errorOf(j).find("/regions/0/apply_to/0: no modality is named 'ct'"), std::string::npos);
  j["regions"] = json::parse(R"([{"region": {"plane": {"point": [0, 0, 0], "normal": [0, 0, 0]}}}])");
  EXPECT_NE(errorOf(j).find("/regions/0/region/plane/normal: must not be the zero vector"), std::string::npos);
  j["regions"] = json::parse(R"([{"region": {"box": {"center": [0, 0, 0], "size": [1, 0, 1]}}}])");
  EXPECT_NE(errorOf(j).find("/regions/0/region/box/size"), std::string::npos);
  j["regions"] = json::parse(R"([{"region": {"plane": {"point": [0, 0, 0], "normal": [1, 0, 0]}, "box": {}}}])");
  EXPECT_NE(errorOf(j).find("a region is exactly one of"), std::string::npos);
  j["regions"] = json::parse(R"([{"region": {"union": [{"labels": {"atlas": "a.nii", "match": ["*_L"]}}]}}])");
  EXPECT_NE(errorOf(j).find("/regions/0/region/union/0/labels/match: needs \"names\""), std::string::npos);
  j = twoModalities();
  j["modalities"][0]["transform"] = {{"matrix", {{1, 0, 0}, {0, 1, 0}}}};
  EXPECT_NE(errorOf(j).find("/modalities/0/transform/matrix"), std::string::npos);
  j["modalities"][0]["transform"] = {{"matrix", {{0, 0, 0, 0}, {0, 1, 0, 0}, {0, 0, 1, 0}, {0, 0, 0, 1}}}};
  EXPECT_NE(errorOf(j).find("/modalities/0/transform/matrix: the matrix is singular"), std::string::npos);
  j["modalities"][0]["transform"] = json::object();
  EXPECT_NE(errorOf(j).find("/modalities/0/transform/file: give exactly one of"), std::string::npos);
  j = twoModalities();
  for (int i = 0; i < 4; ++i) j["modalities"].push_back({{"name", "m" + std::to_string(i)}, {"kind", "MR"}, {"source", {{"phantom", "fireball"}}}});
  EXPECT_NE(errorOf(j).find("/modalities: at most 4 modalities"), std::string::npos);
}

TEST(Study, OrbitAndTransferFunctionChangesAreRead) {
  json j = minimal();
  j["camera"] = {{"orbit_deg_per_frame", 12.5}};
  j["modalities"][0]["transfer_function_changes"] =
      json::parse(R"([{"frame": 3, "transfer_function": {"selection": [[100, 255]]}},
                      {"frame": 7, "transfer_function": {"empty_threshold": 5}}])");
  const Study s = Study::parse(j, "studies/test.json");
  EXPECT_DOUBLE_EQ(s.camera.orbitDegPerFrame, 12.5);
  ASSERT_EQ(s.modalities[0].transferFunctionChanges.size(), 2u);
  EXPECT_EQ(s.modalities[0].transferFunctionChanges[1].frame, 7);
  EXPECT_EQ(*s.modalities[0].transferFunctionChanges[1].spec.emptyThreshold, 5.0);
  j["modalities"][0]["transfer_function_changes"] =
      json::parse(R"([{"frame": 7, "transfer_function": {}}, {"frame": 3, "transfer_function": {}}])");
  EXPECT_NE(errorOf(j).find("/modalities/0/transfer_function_changes/1/frame: changes must come in ascending frames"),
            std::string::npos);
  j["modalities"][0]["transfer_function_changes"] = json::parse(R"([{"frame": 0, "transfer_function": {}}])");
  EXPECT_NE(errorOf(j).find("/modalities/0/transfer_function_changes/0/frame"), std::string::npos);
}

TEST(Study, ShadingGradientOpacityAndMipAreRead) {
  json j = minimal();
  j["render"] = {{"compositing", "mip"}};
  j["modalities"][0]["transfer_function"] =
      json::parse(R"({"shading": {"ambient": 0.1, "specular": 0.5, "shininess": 40, "light": [0, 0, 2]},
                      "gradient_opacity": [[0, 0], [30, 1]]})");
  Study s = Study::parse(j, "studies/test.json");
  EXPECT_EQ(s.render.compositing, Compositing::Mip);
  const TransferFunction tf = s.modalities[0].transferFunction.over(TransferFunction{});
  ASSERT_TRUE(tf.shading);
  EXPECT_DOUBLE_EQ(tf.shading->ambient, 0.1);
  EXPECT_DOUBLE_EQ(tf.shading->diffuse, TransferFunction::Shading{}.diffuse);
  EXPECT_DOUBLE_EQ(tf.shading->shininess, 40);
  EXPECT_EQ(*tf.shading->light, glm::dvec3(0, 0, 1));
  ASSERT_EQ(tf.gradientOpacity.size(), 2u);
  EXPECT_DOUBLE_EQ(tf.gradientOpacityAt(15), 0.5);
  // true: the default lighting; false turns a preset's shading off.
  j["modalities"][0]["transfer_function"] = {{"shading", false}};
  TransferFunction shaded;
  shaded.shading = TransferFunction::Shading{};
  EXPECT_FALSE(Study::parse(j, "studies/test.json").modalities[0].transferFunction.over(shaded).shading);
  j["modalities"][0]["transfer_function"] = {{"shading", true}};
  EXPECT_TRUE(Study::parse(j, "studies/test.json").modalities[0].transferFunction.over({}).shading);
  // Errors name their path.
  j["modalities"][0]["transfer_function"] = json::parse(R"({"shading": {"diffuse": -1}})");
  EXPECT_NE(errorOf(j).find("/modalities/0/transfer_function/shading/diffuse: value -1 is out of range"), std::string::npos)
      << errorOf(j);
  j["modalities"][0]["transfer_function"] = json::parse(R"({"shading": {"light": [0, 0, 0]}})");
  EXPECT_NE(errorOf(j).find("/modalities/0/transfer_function/shading/light: must be a finite non-zero direction"),
            std::string::npos);
  j["modalities"][0]["transfer_function"] = json::parse(R"({"shading": {"glossy": 1}})");
  EXPECT_NE(errorOf(j).find("/modalities/0/transfer_function/shading/glossy: unknown key"), std::string::npos);
  j["modalities"][0]["transfer_function"] = json::parse(R"({"gradient_opacity": [[10, 0.5], [5, 1]]})");
  EXPECT_NE(errorOf(j).find("/modalities/0/transfer_function/gradient_opacity/1: values must be ascending"),
            std::string::npos);
  j["modalities"][0]["transfer_function"] = json::parse(R"({"gradient_opacity": [[-1, 0.5]]})");
  EXPECT_NE(errorOf(j).find("gradient_opacity/0: gradient magnitudes are >= 0"), std::string::npos);
  j["modalities"][0]["transfer_function"] = json::object();
  j["render"] = {{"compositing", "max"}};
  EXPECT_NE(errorOf(j).find("/render/compositing"), std::string::npos);
}

TEST(Study, OutOfCoreSettingsParse) {
  const auto s = Study::parse(nlohmann::json::parse(R"({"modalities": [{"kind": "SPECT", "source": {"phantom": "fireball"}}],
    "out_of_core": {"store": "st", "span_frames": 10, "memory_budget": "2G", "block_bytes": 65536}})"),
                              "dir/s.json");
  ASSERT_TRUE(s.outOfCore.has_value());
  EXPECT_EQ(s.outOfCore->spanFrames, 10);
  EXPECT_EQ(s.outOfCore->memoryBudget, std::size_t(2) << 30);
  EXPECT_EQ(*s.outOfCore->blockBytes, 65536u);
  EXPECT_EQ(s.outOfCore->store->string(), (std::filesystem::path("dir") / "st").string());
  try {
    Study::parse(nlohmann::json::parse(R"({"modalities": [{"kind": "SPECT", "source": {"phantom": "fireball"}}],
      "out_of_core": {"span_frames": -1}})"),
                 "s.json");
    FAIL() << "no error";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("/out_of_core/span_frames"), std::string::npos) << e.what();
  }
}

TEST(Study, EveryShippedStudyParses) {
  int n = 0;
  for (const auto& e : std::filesystem::directory_iterator(std::filesystem::path(TVCAST_SOURCE_DIR) / "studies")) {
    if (e.path().extension() != ".json") continue;
    EXPECT_NO_THROW(Study::load(e.path())) << e.path();
    ++n;
  }
  EXPECT_GE(n, 11);
}

TEST(Study, PointsBeyondAnyBodyAreRefusedByPath) {
  json j = minimal();
  j["camera"] = {{"eye", {0, -1e300, 0}}};
  EXPECT_NE(errorOf(j).find("/camera/eye: expected numbers within"), std::string::npos) << errorOf(j);
  j = minimal();
  j["regions"] = json::parse(R"([{"region": {"plane": {"point": [1e12, 0, 0], "normal": [1, 0, 0]}}}])");
  EXPECT_NE(errorOf(j).find("/regions/0/region/plane/point: expected numbers within"), std::string::npos) << errorOf(j);
}

TEST(Study, UnreadableStudyFilesNameThemselves) {
  const auto dir = std::filesystem::temp_directory_path() / "tvcast_study_errors";
  std::filesystem::create_directories(dir);
  auto error = [](const std::filesystem::path& p) {
    try {
      Study::load(p);
    } catch (const InputError& e) {
      return std::string(e.what());
    }
    return std::string();
  };
  EXPECT_EQ(error(dir), dir.string() + ": is a folder, not the study file");
  std::ofstream(dir / "big.json") << R"({"modalities": [{"kind": "SPECT", "source": {"phantom": "fireball", "size": 1e400}}]})";
  EXPECT_NE(error(dir / "big.json").find(": not valid JSON: a number beyond the range of a double"), std::string::npos)
      << error(dir / "big.json");
  EXPECT_EQ(error(dir / "big.json").find("[json.exception"), std::string::npos);
  std::ofstream(dir / "cut.json") << R"({"modalities": [)";
  EXPECT_EQ(error(dir / "cut.json").rfind((dir / "cut.json").string() + ": not valid JSON: ", 0), 0u) << error(dir / "cut.json");
  std::filesystem::remove_all(dir);
}
