#include <gtest/gtest.h>

#include <cmath>

#include "dicom_loader.h"
#include "test_data.h"

using namespace tvcast;
namespace fs = std::filesystem;

namespace {
constexpr std::size_t kLimit = std::size_t(8) << 30;
fs::path pydicom(const std::string& name) {
  return testdata::require("/usr/lib/python3/dist-packages/pydicom/data/test_files/" + name, "python3-pydicom");
}
}  // namespace

// Expected values are pydicom's reading of the same files (an independent reader).
TEST(DicomLoader, MrSmallWithItsGeometry) {
  const Sequence s = loadDicom(pydicom("MR_small.dcm"), "", kLimit);
  EXPECT_EQ(s.dims(), (Dims{64, 64, 1}));
  const glm::dmat4& w = s.worldFromIndex();
  EXPECT_NEAR(w[0][0], 0.3125, 1e-6);  // PixelSpacing, orientation 1\0\0\0\1\0
  EXPECT_NEAR(w[1][1], 0.3125, 1e-6);
  EXPECT_NEAR(w[3][0], -83.9063, 1e-4);  // ImagePositionPatient
  EXPECT_NEAR(w[3][1], -91.2, 1e-4);
  EXPECT_NEAR(w[3][2], 6.6406, 1e-4);
  const Volume v = s.frame(0);
  EXPECT_EQ(v.get(20, 10, 0), 316.0);  // row 10, column 20
  EXPECT_EQ(v.get(5, 30, 0), 292.0);
  EXPECT_EQ(s.valueRange().lo, 127.0);
  EXPECT_EQ(s.valueRange().hi, 2145.0);
  EXPECT_EQ(s.type(), VoxelType::UInt16);
}

TEST(DicomLoader, CtSmallAppliesRescaleSlopeAndIntercept) {
  const Sequence s = loadDicom(pydicom("CT_small.dcm"), "", kLimit);
  EXPECT_EQ(s.dims(), (Dims{128, 128, 1}));
  EXPECT_NEAR(s.worldFromIndex()[0][0], 0.661468, 1e-6);
  EXPECT_NEAR(s.worldFromIndex()[3][2], -75.7, 1e-4);
  const Volume v = s.frame(0);
  EXPECT_EQ(v.get(20, 10, 0), -839.0);  // Hounsfield units: stored value - 1024
  EXPECT_EQ(v.get(5, 30, 0), -606.0);
  EXPECT_EQ(s.valueRange().lo, -896.0);
  EXPECT_EQ(s.type(), VoxelType::Float32);  // negative values
}

TEST(DicomLoader, TruncatedAndNonImageObjectsAreRefused) {
  const std::string t = testdata::errorOf([] { loadDicom(pydicom("MR_truncated.dcm"), "", kLimit); });
  EXPECT_NE(t.find("MR_truncated.dcm: truncated"), std::string::npos) << t;
  const std::string r = testdata::errorOf([] { loadDicom(pydicom("rtstruct.dcm"), "", kLimit); });
  EXPECT_NE(r.find("rtstruct.dcm: "), std::string::npos) << r;
  EXPECT_NE(testdata::errorOf([] { loadDicom("/nonexistent/dicom", "", kLimit); }).find("no such file or folder"),
            std::string::npos);
}

TEST(DicomLoader, FolderWithoutImagesIsRefused) {
  const fs::path dir = fs::temp_directory_path() / "tvcast_dicom_empty";
  fs::remove_all(dir);
  fs::create_directories(dir);
  fs::copy_file(pydicom("rtstruct.dcm"), dir / "rtstruct.dcm");
  const std::string e = testdata::errorOf([&] { loadDicom(dir, "", kLimit); });
  EXPECT_NE(e.find("no DICOM image series in this folder"), std::string::npos) << e;
  fs::remove_all(dir);
}

TEST(DicomLoader, SeriesRoundTripAndChoiceByUidOrDescription) {
  const fs::path dir = fs::temp_directory_path() / "tvcast_dicom_series";
  fs::remove_all(dir);
  const glm::dmat3 rot(glm::dvec3(0.8, 0.6, 0), glm::dvec3(-0.6, 0.8, 0), glm::dvec3(0, 0, 1));
  Volume a({6, 5, 4}, VoxelType::UInt16, makeWorldFromIndex({0.9, 1.1, 2.0}, {-20, 10, 5}, rot));
  for (std::size_t i = 0; i < a.dims().count(); ++i) a.set(i, double(i * 37 % 3000));
  Volume b({3, 3, 3}, VoxelType::UInt16, makeWorldFromIndex({1, 1, 1}, {0, 0, 0}));
  writeDicomSeries(dir, a, "1.2.826.0.1.3680043.2.1125.1.77", "baseline");
  writeDicomSeries(dir / "b", b, "1.2.826.0.1.3680043.2.1125.1.78", "follow-up");
  // Two series in one folder tree? GDCM lists the folder itself: copy b's files next to a's.
  for (const auto& e : fs::directory_iterator(dir / "b")) fs::copy_file(e.path(), dir / ("b_" + e.path().filename().string()));
  fs::remove_all(dir / "b");
  const auto series = listDicomSeries(dir);
  ASSERT_EQ(series.size(), 2u);
  const std::string e = testdata::errorOf([&] { loadDicom(dir, "", kLimit); });
  EXPECT_NE(e.find("2 series in this folder; choose one by UID or description"), std::string::npos) << e;
  const Sequence byUid = loadDicom(dir, "1.2.826.0.1.3680043.2.1125.1.77", kLimit);
  const Sequence byName = loadDicom(dir, "baseline", kLimit);
  EXPECT_EQ(byUid.dims(), (Dims{6, 5, 4}));
  EXPECT_TRUE(byUid.frame(0).sameGeometry(a, 1e-4));
  EXPECT_TRUE(byName.frame(0).sameGeometry(a, 1e-4));
  const Volume back = byUid.frame(0);
  for (std::size_t i = 0; i < a.dims().count(); ++i) ASSERT_EQ(back.get(i), a.get(i)) << i;
  EXPECT_EQ(loadDicom(dir, "follow-up", kLimit).dims(), (Dims{3, 3, 3}));
  EXPECT_NE(testdata::errorOf([&] { loadDicom(dir, "nope", kLimit); }).find("no series with UID or description \"nope\""),
            std::string::npos);
  fs::remove_all(dir);
}

TEST(DicomLoader, MultiFrameFileIsOneVolume) {
  // rtdose.dcm: 15 frames of 10x10, GridFrameOffsetVector 5 mm apart (pydicom's reading).
  const Sequence s = loadDicom(pydicom("rtdose.dcm"), "", kLimit);
  EXPECT_EQ(s.dims(), (Dims{10, 10, 15}));
  EXPECT_NEAR(s.worldFromIndex()[2][2], 5.0, 1e-6);
  EXPECT_NEAR(s.worldFromIndex()[3][2], -761.87, 1e-3);
  EXPECT_EQ(s.frame(0).get(4, 3, 1), 1081000.0);
}
