#include <gtest/gtest.h>

#include <fstream>
#include <glm/gtc/matrix_transform.hpp>

#include "transform_io.h"

using namespace tvcast;

TEST(TransformIo, AffineRoundTripThroughItkFiles) {
  glm::dmat4 m = glm::translate(glm::dmat4(1.0), glm::dvec3(10, -4, 2.5));
  m = glm::rotate(m, glm::radians(8.0), glm::dvec3(0, 0, 1));
  m = glm::scale(m, glm::dvec3(1.0, 1.1, 0.9));
  for (const char* ext : {".tfm", ".txt", ".h5"}) {
    const auto p = std::filesystem::temp_directory_path() / (std::string("tvcast_transform") + ext);
    writeTransformFile(p, m);
    const glm::dmat4 back = readTransformFile(p);
    for (int c = 0; c < 4; ++c)
      for (int r = 0; r < 4; ++r) EXPECT_NEAR(back[c][r], m[c][r], 1e-12) << ext;
    std::filesystem::remove(p);
  }
}

TEST(TransformIo, MissingAndCorruptFilesAreClearErrors) {
  try {
    readTransformFile("/nonexistent/t.tfm");
    FAIL();
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("/nonexistent/t.tfm"), std::string::npos);
  }
  const auto p = std::filesystem::temp_directory_path() / "tvcast_corrupt.tfm";
  std::ofstream(p) << "#Insight Transform File V1.0\nTransform: NoSuchTransform_double_3_3\nParameters: 1 2\n";
  try {
    readTransformFile(p);
    FAIL();
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find(p.string()), std::string::npos);
  }
  std::filesystem::remove(p);
}

TEST(TransformIo, MalformedFilesNameThemselvesOnOneLine) {
  const auto p = std::filesystem::temp_directory_path() / "tvcast_malformed.tfm";
  for (const char* text : {"#Insight Transform File V1.0\n#Transform 0\nTransform: Foo\nParameters: 1 2\n", "", "a:b\nc\n:",
                           "Transform: AffineTransform_double_3_3\nParameters: 1 0 0 0 1 0 0 0 1 0 0 0\nFixedParameters: 0 0\n"}) {
    std::ofstream(p) << text;
    try {
      readTransformFile(p);
      ADD_FAILURE() << "read: " << text;
    } catch (const std::runtime_error& e) {
      const std::string w = e.what();
      EXPECT_EQ(w.rfind(p.string() + ": cannot read the transform: ", 0), 0u) << w;
      EXPECT_EQ(w.find('\n'), std::string::npos) << w;
      EXPECT_EQ(w.find("ITK ERROR"), std::string::npos) << w;
    }
  }
  std::filesystem::remove(p);
  // A folder is not a transform file.
  EXPECT_THROW(readTransformFile(std::filesystem::temp_directory_path()), std::runtime_error);
}
