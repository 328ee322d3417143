#include <gtest/gtest.h>

#include <fstream>
#include <functional>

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

// Files on which GDCM aborts the process (an assert in its parser): read in a child first, so a
// bad file is refused by name, and one beside a good series is left out with a warning.
TEST(DicomLoader, FilesThatStopTheParserAreRefusedOrLeftOut) {
  const fs::path dir = fs::temp_directory_path() / "tvcast_dicom_hostile";
  fs::remove_all(dir);
  fs::create_directories(dir);
  const fs::path zeros = dir / "zeros.dcm";
  {
    std::ofstream out(zeros, std::ios::binary);
    out << std::string(128, '\0') << "DICM";
  }
  for (const fs::path& bad : {zeros, pydicom("rtdose_1frame.dcm")}) {
    const std::string e = testdata::errorOf([&] { loadDicom(bad, "", kLimit); });
    EXPECT_EQ(e.rfind(bad.string() + ": ", 0), 0u) << e;
    EXPECT_NE(e.find("not a file tvcast can read"), std::string::npos) << e;
  }
  Volume a({5, 4, 3}, VoxelType::UInt16, makeWorldFromIndex({1, 1, 2}, {0, 0, 0}));
  for (std::size_t i = 0; i < a.dims().count(); ++i) a.set(i, double(i * 11 % 900));
  writeDicomSeries(dir, a, "1.2.826.0.1.3680043.2.1125.1.79", "good");
  fs::copy_file(pydicom("rtdose_1frame.dcm"), dir / "rtdose_1frame.dcm");
  std::vector<std::string> skipped;
  const auto series = listDicomSeries(dir, &skipped);
  ASSERT_EQ(series.size(), 1u);
  EXPECT_EQ(series[0].files.size(), 3u);
  EXPECT_EQ(skipped.size(), 2u);
  const Volume back = loadDicom(dir, "", kLimit).frame(0);
  for (std::size_t i = 0; i < a.dims().count(); ++i) ASSERT_EQ(back.get(i), a.get(i)) << i;
  fs::remove_all(dir);
}

namespace {
// Replaces the first occurrence of `from` (else of `orElse`, with `orElseTo`) in a file by `to`
// (same length).
void patchBytes(const fs::path& p, const std::string& from, const std::string& to, const std::string& orElse = "",
                const std::string& orElseTo = "") {
  std::ifstream in(p, std::ios::binary);
  std::string bytes((std::istreambuf_iterator<char>(in)), {});
  in.close();
  std::size_t at = bytes.find(from);
  if (at != std::string::npos) bytes.replace(at, from.size(), to);
  else if (!orElse.empty() && (at = bytes.find(orElse)) != std::string::npos) bytes.replace(at, orElse.size(), orElseTo);
  ASSERT_NE(at, std::string::npos) << from;
  std::ofstream(p, std::ios::binary | std::ios::trunc) << bytes;
}
}  // namespace

// Geometry GDCM and ITK would make up is refused naming the tag.
TEST(DicomLoader, GeometryThatCannotBeRightIsRefusedByTag) {
  const fs::path dir = fs::temp_directory_path() / "tvcast_dicom_geometry";
  Volume v({4, 4, 4}, VoxelType::UInt16, makeWorldFromIndex({7, 7, 3}, {0, 0, 0}));
  for (std::size_t i = 0; i < v.dims().count(); ++i) v.set(i, double(i));
  struct Case {
    std::function<void()> edit;
    std::string expect;
  };
  const fs::path first = dir / "slice1000.dcm";
  const Case cases[] = {
      {[&] { fs::remove(dir / "slice1001.dcm"); }, "the slices are unevenly spaced"},
      {[&] { fs::copy_file(dir / "slice1002.dcm", dir / "slice2002.dcm"); }, "two slices lie at one ImagePositionPatient"},
      {[&] { patchBytes(first, "7\\7", "0\\7"); }, "PixelSpacing (0028,0030) '0\\7' is not two positive spacings"},
      {[&] { patchBytes(first, "1\\0\\0\\0\\1\\0", "1\\0\\0\\1\\0\\0"); }, "its row and column are not perpendicular"},
      {[&] {  // explicit VR, else implicit VR little endian
         patchBytes(first, std::string("\x28\x00\x02\x00US\x02\x00\x01\x00", 10), std::string("\x28\x00\x02\x00US\x02\x00\x03\x00", 10),
                    std::string("\x28\x00\x02\x00\x02\x00\x00\x00\x01\x00", 10), std::string("\x28\x00\x02\x00\x02\x00\x00\x00\x03\x00", 10));
       },
       "SamplesPerPixel (0028,0002) is 3"},
  };
  for (const Case& c : cases) {
    fs::remove_all(dir);
    writeDicomSeries(dir, v, "1.2.826.0.1.3680043.2.1125.1.80", "geometry");
    EXPECT_EQ(loadDicom(dir, "", kLimit).dims(), (Dims{4, 4, 4}));  // as written: fine
    c.edit();
    const std::string e = testdata::errorOf([&] { loadDicom(dir, "", kLimit); });
    EXPECT_NE(e.find(c.expect), std::string::npos) << e;
  }
  fs::remove_all(dir);
}
