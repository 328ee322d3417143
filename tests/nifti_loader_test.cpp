#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <fstream>
#include <functional>

#include "core/json_object.h"
#include "core/memory.h"
#include "nifti_loader.h"
#include "nifti_writer.h"
#include "source_loader.h"
#include "test_data.h"

using namespace tvcast;
namespace fs = std::filesystem;

namespace {
constexpr std::size_t kLimit = std::size_t(8) << 30;

fs::path temp(const std::string& name) { return fs::temp_directory_path() / ("tvcast_nifti_" + name); }


Volume ramp(Dims d, VoxelType t, const glm::dmat4& w) {
  Volume v(d, t, w);
  for (std::size_t i = 0; i < d.count(); ++i) v.set(i, double(i % 200) + 1);
  return v;
}

// Patches bytes of an uncompressed .nii file in place (a test's own file).
void patch(const fs::path& p, std::streamoff offset, const void* data, std::size_t n) {
  std::fstream f(p, std::ios::in | std::ios::out | std::ios::binary);
  f.seekp(offset);
  f.write(static_cast<const char*>(data), std::streamsize(n));
}
}  // namespace

TEST(NiftiLoader, Ch2betGeometryAsItkReadsIt) {
  const Sequence s = loadNifti(testdata::ch2bet(), kLimit);
  EXPECT_EQ(s.dims(), (Dims{181, 217, 181}));
  EXPECT_EQ(s.frameCount(), 1);
  EXPECT_EQ(s.type(), VoxelType::UInt8);
  const glm::dmat4& w = s.worldFromIndex();
  // 1 mm voxels, LPS: ITK flips the RAS x and y axes of the file.
  EXPECT_NEAR(w[0][0], -1.0, 1e-6);
  EXPECT_NEAR(w[1][1], -1.0, 1e-6);
  EXPECT_NEAR(w[2][2], 1.0, 1e-6);
  EXPECT_NEAR(w[3][0], 90.0, 1e-4);
  EXPECT_NEAR(w[3][1], 125.0, 1e-4);
  EXPECT_NEAR(w[3][2], -71.0, 1e-4);
  EXPECT_GT(s.valueRange().hi, 100.0);
}

TEST(NiftiLoader, AalLabelsAreIntegers) {
  const Sequence s = loadNifti(testdata::aal(), kLimit);
  EXPECT_EQ(s.dims(), (Dims{181, 217, 181}));
  EXPECT_TRUE(s.type() == VoxelType::UInt8 || s.type() == VoxelType::UInt16);
  EXPECT_EQ(s.valueRange().lo, 0.0);
  EXPECT_GE(s.valueRange().hi, 90.0);  // 116 regions in AAL (some builds number them up to 9170)
  const Volume v = s.frame(0);
  for (std::size_t i = 0; i < v.dims().count(); i += 997) EXPECT_EQ(v.get(i), std::floor(v.get(i)));
}

TEST(NiftiLoader, Example4dIsObliqueWithTwoFrames) {
  const Sequence s = loadNifti(testdata::nibabel("example4d.nii.gz"), kLimit);
  EXPECT_EQ(s.dims(), (Dims{128, 96, 24}));
  EXPECT_EQ(s.frameCount(), 2);
  const glm::dmat4& w = s.worldFromIndex();
  double offDiagonal = 0;
  for (int c = 0; c < 3; ++c)
    for (int r = 0; r < 3; ++r)
      if (c != r) offDiagonal += std::abs(w[c][r]);
  EXPECT_GT(offDiagonal, 0.01);  // oblique
  EXPECT_NEAR(s.timing()[1].start_s - s.timing()[0].start_s, s.timing()[0].duration_s, 1e-9);
  EXPECT_GT(s.valueRange().hi, s.valueRange().lo);
}

TEST(NiftiLoader, FunctionalHasTwentyFrames) {
  const Sequence s = loadNifti(testdata::nibabel("functional.nii"), kLimit);
  EXPECT_EQ(s.dims(), (Dims{17, 21, 3}));
  EXPECT_EQ(s.frameCount(), 20);
  EXPECT_DOUBLE_EQ(s.timing()[19].start_s, 38.0);  // pixdim[4] = 2 s
  // The value range covers every frame, not only the first.
  ValueRange first = s.frame(0).valueRange();
  ValueRange all = s.valueRange();
  EXPECT_LE(all.lo, first.lo);
  EXPECT_GE(all.hi, first.hi);
}

TEST(NiftiLoader, RoundTripKeepsVoxelsGeometryAndTypes) {
  const glm::dmat4 w = makeWorldFromIndex({0.8, 1.2, 2.5}, {-10, 20, 5},
                                          glm::dmat3(glm::dvec3(0, 1, 0), glm::dvec3(-1, 0, 0), glm::dvec3(0, 0, 1)));
  for (VoxelType t : {VoxelType::UInt8, VoxelType::UInt16, VoxelType::Float32}) {
    std::vector<Volume> frames{ramp({7, 5, 3}, t, w), ramp({7, 5, 3}, t, w)};
    frames[1].set(3, 7);
    const fs::path p = temp("roundtrip.nii.gz");
    writeNifti(p, frames, 2.5);
    const Sequence s = loadNifti(p, kLimit);
    EXPECT_EQ(s.frameCount(), 2);
    EXPECT_EQ(s.type(), t) << "integer files keep their type, float files stay float";
    EXPECT_TRUE(s.frame(0).sameGeometry(frames[0], 1e-5));
    EXPECT_EQ(s.frame(1).get(3), 7.0);
    EXPECT_EQ(s.frame(0).get(5), frames[0].get(5));
    EXPECT_DOUBLE_EQ(s.timing()[1].start_s, 2.5);
    fs::remove(p);
  }
}

TEST(NiftiLoader, FractionalAndNegativeValuesStayFloat) {
  Volume v({4, 4, 4}, VoxelType::Float32);
  v.set(0, -3.5);
  v.set(1, 0.25);
  const fs::path p = temp("float.nii");
  writeNifti(p, {v});
  const Sequence s = loadNifti(p, kLimit);
  EXPECT_EQ(s.type(), VoxelType::Float32);
  EXPECT_EQ(s.frame(0).get(0), -3.5);
  EXPECT_EQ(s.valueRange().lo, -3.5);
  fs::remove(p);
}

TEST(NiftiLoader, BidsSidecarGivesUnequalFrameTimes) {
  std::vector<Volume> frames(3, ramp({3, 3, 3}, VoxelType::UInt16, glm::dmat4(1.0)));
  const fs::path p = temp("pet.nii.gz");
  writeNifti(p, frames);
  std::ofstream(temp("pet.json")) << R"({"FrameTimesStart": [0, 30, 90], "FrameDuration": [30, 60, 120]})";
  const Sequence s = loadNifti(p, kLimit);
  EXPECT_DOUBLE_EQ(s.timing()[2].start_s, 90.0);
  EXPECT_DOUBLE_EQ(s.timing()[2].duration_s, 120.0);
  std::ofstream(temp("pet.json")) << R"({"FrameTimesStart": [0, 30], "FrameDuration": [30, 60]})";
  EXPECT_NE(testdata::errorOf([&] { loadNifti(p, kLimit); }).find("pet.json: /FrameTimesStart: expected 3 numbers"),
            std::string::npos);
  fs::remove(p);
  fs::remove(temp("pet.json"));
}

TEST(NiftiLoader, BidsSidecarGivesTheValuesUnit) {
  std::vector<Volume> frames(2, ramp({3, 3, 3}, VoxelType::UInt16, glm::dmat4(1.0)));
  const fs::path p = temp("units.nii.gz");
  writeNifti(p, frames);
  EXPECT_EQ(loadNifti(p, kLimit).units(), "");  // no sidecar: unknown
  std::ofstream(temp("units.json")) << R"({"Units": "Bq/mL"})";
  EXPECT_EQ(loadNifti(p, kLimit).units(), "Bq/mL");
  std::ofstream(temp("units.json")) << R"({"Units": 3})";
  EXPECT_NE(testdata::errorOf([&] { loadNifti(p, kLimit); }).find("units.json: /Units: expected the values' unit"),
            std::string::npos);
  fs::remove(p);
  fs::remove(temp("units.json"));
}

TEST(NiftiLoader, BidsBoldSidecarGivesTheRepetitionTime) {
  std::vector<Volume> frames(3, ramp({3, 3, 3}, VoxelType::UInt16, glm::dmat4(1.0)));
  const fs::path p = temp("bold.nii.gz");
  writeNifti(p, frames);
  std::ofstream(temp("bold.json")) << R"({"RepetitionTime": 2.5})";
  const Sequence s = loadNifti(p, kLimit);
  EXPECT_DOUBLE_EQ(s.timing()[2].start_s, 5.0);
  EXPECT_DOUBLE_EQ(s.timing()[2].duration_s, 2.5);
  std::ofstream(temp("bold.json")) << R"({"RepetitionTime": -1})";
  EXPECT_NE(testdata::errorOf([&] { loadNifti(p, kLimit); }).find("bold.json: /RepetitionTime: expected seconds"),
            std::string::npos);
  fs::remove(p);
  fs::remove(temp("bold.json"));
}

TEST(NiftiLoader, AStudySourceGivesItsOwnFrameTimesAndUnit) {
  std::vector<Volume> frames(2, ramp({3, 3, 3}, VoxelType::UInt16, glm::dmat4(1.0)));
  const fs::path p = temp("timed.nii.gz");
  writeNifti(p, frames);
  auto load = [&](const std::string& extra) {
    const nlohmann::json j = nlohmann::json::parse(R"({"name": "t", "modalities": [{"kind": "PET", "source": {"nifti": ")" +
                                                   p.string() + "\"" + extra + "}}]}");
    const Study st = Study::parse(j, temp("timed-study.json"));
    return loadSource(st, st.modalities[0]);
  };
  const Sequence s = load(R"(, "frame_times_s": [0, 40], "frame_durations_s": [40, 80], "units": "kBq/mL")");
  EXPECT_DOUBLE_EQ(s.timing()[1].start_s, 40.0);
  EXPECT_DOUBLE_EQ(s.timing()[1].duration_s, 80.0);
  EXPECT_EQ(s.units(), "kBq/mL");
  EXPECT_NE(testdata::errorOf([&] { load(R"(, "frame_times_s": [0])"); }).find("/modalities/0/source/frame_times_s: expected 2 numbers"),
            std::string::npos);
  EXPECT_NE(testdata::errorOf([&] { load(R"(, "frame_times_s": [5, 1])"); }).find("starts before the one before it"),
            std::string::npos);
  EXPECT_NE(testdata::errorOf([&] { load(R"(, "frame_durations_s": [1, 0])"); }).find("frame_durations_s: expected seconds > 0"),
            std::string::npos);
  fs::remove(p);
}

TEST(NiftiLoader, AnArraySourceWithoutItsArrayIsAnErrorNamingIt) {
  const nlohmann::json j = nlohmann::json::parse(R"({"name": "a", "modalities": [{"kind": "PET", "source": {"array": "pet"}}]})");
  const Study st = Study::parse(j, temp("array-study.json"));
  const std::string e = testdata::errorOf([&] { loadSource(st, st.modalities[0]); });
  EXPECT_NE(e.find("/modalities/0/source/array: no array named 'pet' was given"), std::string::npos) << e;
  SourceArrays arrays;
  arrays.emplace("pet", Sequence::fromFrames("pet", {ramp({2, 2, 2}, VoxelType::UInt8, glm::dmat4(1.0))}));
  EXPECT_EQ(loadSource(st, st.modalities[0], &arrays).dims(), (Dims{2, 2, 2}));
}

TEST(NiftiLoader, FrameListMustShareGeometry) {
  const fs::path a = temp("f0.nii"), b = temp("f1.nii"), c = temp("f2.nii");
  writeNifti(a, {ramp({4, 4, 4}, VoxelType::UInt8, glm::dmat4(1.0))});
  writeNifti(b, {ramp({4, 4, 4}, VoxelType::UInt16, glm::dmat4(1.0))});
  writeNifti(c, {ramp({4, 4, 5}, VoxelType::UInt8, glm::dmat4(1.0))});
  const Sequence s = loadNiftiFrames({a, b}, kLimit);
  EXPECT_EQ(s.frameCount(), 2);
  const std::string e = testdata::errorOf([&] { loadNiftiFrames({a, c}, kLimit); });
  EXPECT_NE(e.find("f2.nii: dims or geometry differ from the first frame"), std::string::npos) << e;
  for (const auto& p : {a, b, c}) fs::remove(p);
}

TEST(NiftiLoader, MissingTruncatedAndCorruptFilesAreRefused) {
  EXPECT_NE(testdata::errorOf([] { loadNifti("/nonexistent/x.nii.gz", kLimit); }).find("/nonexistent/x.nii.gz: no such file"),
            std::string::npos);
  // A truncated copy of a real file.
  const fs::path src = testdata::nibabel("example4d.nii.gz"), cut = temp("truncated.nii.gz");
  {
    std::ifstream in(src, std::ios::binary);
    std::string bytes((std::istreambuf_iterator<char>(in)), {});
    std::ofstream(cut, std::ios::binary) << bytes.substr(0, bytes.size() / 2);
  }
  const std::string e = testdata::errorOf([&] { loadNifti(cut, kLimit); });
  EXPECT_NE(e.find(cut.string() + ": truncated"), std::string::npos) << e;
  fs::remove(cut);
  // Not NIfTI at all.
  const fs::path junk = temp("junk.nii");
  std::ofstream(junk) << "this is not an image";
  EXPECT_NE(testdata::errorOf([&] { loadNifti(junk, kLimit); }).find(junk.string()), std::string::npos);
  fs::remove(junk);
}

TEST(NiftiLoader, AbsurdDimsAreRefusedBeforeAllocating) {
  const fs::path p = temp("huge.nii");
  writeNifti(p, {ramp({4, 4, 4}, VoxelType::UInt8, glm::dmat4(1.0))});
  const std::int16_t dims[5] = {4, 30000, 30000, 30000, 1};  // dim[0..4] at byte 40
  patch(p, 40, dims, sizeof dims);
  const std::string e = testdata::errorOf([&] { loadNifti(p, kLimit); });
  EXPECT_NE(e.find("dims 30000x30000x30000x1 need"), std::string::npos) << e;
  fs::remove(p);
}

TEST(NiftiLoader, NaNVoxelsAreRefused) {
  Volume v({3, 3, 3}, VoxelType::Float32);
  v.data<float>()[13] = std::nanf("");
  const fs::path p = temp("nan.nii");
  writeNifti(p, {v});
  const std::string e = testdata::errorOf([&] { loadNifti(p, kLimit); });
  EXPECT_NE(e.find("nan.nii: voxel 13 is NaN or infinite"), std::string::npos) << e;
  fs::remove(p);
}

TEST(NiftiLoader, SingularDirectionIsRefused) {
  const fs::path p = temp("singular.nii");
  writeNifti(p, {ramp({4, 4, 4}, VoxelType::UInt8, glm::dmat4(1.0))});
  // qform_code 0, sform_code 1 with an sform whose first two rows are equal.
  const std::int16_t codes[2] = {0, 1};
  patch(p, 252, codes, sizeof codes);
  const float rows[12] = {1, 0, 0, 0, 1, 0, 0, 0, 0, 0, 1, 0};
  patch(p, 280, rows, sizeof rows);
  const std::string e = testdata::errorOf([&] { loadNifti(p, kLimit); });
  EXPECT_NE(e.find(p.string() + ": "), std::string::npos) << e;
  EXPECT_NE(e.find("singular sform"), std::string::npos) << e;
  fs::remove(p);
}

namespace {
void expectSameSequence(const Sequence& a, const Sequence& b, const std::vector<int>& order) {
  ASSERT_EQ(a.frameCount(), b.frameCount());
  EXPECT_EQ(a.type(), b.type());
  EXPECT_TRUE(a.dims() == b.dims());
  EXPECT_EQ(a.valueRange().lo, b.valueRange().lo);
  EXPECT_EQ(a.valueRange().hi, b.valueRange().hi);
  for (int f = 0; f < a.frameCount(); ++f) EXPECT_DOUBLE_EQ(a.timing()[std::size_t(f)].start_s, b.timing()[std::size_t(f)].start_s);
  for (int f : order) {
    const Volume x = a.frame(f), y = b.frame(f);
    EXPECT_TRUE(x.sameGeometry(y, 1e-9)) << "frame " << f;
    for (std::size_t i = 0; i < x.dims().count(); ++i)
      if (x.get(i) != y.get(i)) {
        ADD_FAILURE() << "frame " << f << " voxel " << i << ": " << x.get(i) << " != " << y.get(i);
        break;
      }
  }
}
}  // namespace

TEST(NiftiLoader, StreamedFileGivesTheFramesOfAWholeRead) {
  const glm::dmat4 w = makeWorldFromIndex({1.5, 1.0, 2.0}, {3, -4, 5}, glm::dmat3(1.0));
  const Dims d{9, 7, 5};
  for (VoxelType t : {VoxelType::UInt8, VoxelType::UInt16, VoxelType::Float32})
    for (const char* name : {"stream.nii", "stream.nii.gz"}) {
      std::vector<Volume> frames;
      for (int f = 0; f < 6; ++f) {
        Volume v(d, t, w);
        for (std::size_t i = 0; i < d.count(); ++i) v.set(i, double((i * 7 + std::size_t(f) * 31) % 250) + (t == VoxelType::Float32 ? 0.5 : 0.0));
        frames.push_back(std::move(v));
      }
      const fs::path p = temp(name);
      writeNifti(p, frames, 2.0);
      const Sequence whole = loadNifti(p, kLimit);
      const double frameBytes = double(d.count()) * 4.0;
      // Chunks of one frame and of two, frames asked for in order and out of order.
      for (std::size_t hold : {std::size_t(1), std::size_t(2 * frameBytes)}) {
        const Sequence streamed = loadNifti(p, kLimit, hold);
        expectSameSequence(whole, streamed, {0, 1, 2, 3, 4, 5, 5, 2, 0, 3});
      }
      fs::remove(p);
    }
  // A real 4D file (int16 with negative values: float).
  const fs::path real = testdata::nibabel("example4d.nii.gz");
  expectSameSequence(loadNifti(real, kLimit), loadNifti(real, kLimit, 1), {1, 0, 1});
}

TEST(NiftiLoader, StreamedFileNamesItselfWhenAFrameCannotBeRead) {
  std::vector<Volume> frames(4, ramp({6, 6, 6}, VoxelType::UInt16, glm::dmat4(1.0)));
  const fs::path p = temp("vanishing.nii");
  writeNifti(p, frames);
  const Sequence s = loadNifti(p, kLimit, 1);
  EXPECT_EQ(s.frame(0).get(5), frames[0].get(5));
  fs::remove(p);  // the file goes away after its first pass
  const std::string e = testdata::errorOf([&] { s.frame(3); });
  EXPECT_NE(e.find(p.string() + ": cannot read the voxels of frames 3 to 3"), std::string::npos) << e;
}

TEST(NiftiLoader, StreamedFrameListGivesTheFramesOfAHeldOne) {
  const fs::path a = temp("l0.nii"), b = temp("l1.nii.gz"), c = temp("l2.nii");
  writeNifti(a, {ramp({5, 4, 3}, VoxelType::UInt8, glm::dmat4(1.0))});
  Volume wide = ramp({5, 4, 3}, VoxelType::UInt16, glm::dmat4(1.0));
  wide.set(2, 4000);
  writeNifti(b, {wide});
  writeNifti(c, {ramp({5, 4, 3}, VoxelType::UInt8, glm::dmat4(1.0))});
  const Sequence held = loadNiftiFrames({a, b, c}, kLimit), streamed = loadNiftiFrames({a, b, c}, kLimit, 1);
  EXPECT_EQ(streamed.type(), VoxelType::UInt16) << "the widest frame's type";
  expectSameSequence(held, streamed, {2, 0, 1});
  for (const auto& p : {a, b, c}) fs::remove(p);
}

TEST(NiftiLoader, StudyBudgetBoundsWhatTheLoaderHolds) {
  Study study;
  const std::size_t machine = sourceHoldBytes(study);
  EXPECT_EQ(machine, physicalMemory() / 4);
  study.outOfCore = OutOfCoreSpec{};
  study.outOfCore->memoryBudget = std::size_t(1) << 30;
  EXPECT_EQ(sourceHoldBytes(study), std::min(machine, std::size_t(1) << 28));
}

// Header fields ITK would take with a made-up geometry are refused, naming the field.
TEST(NiftiLoader, GeometryThatCannotBeRightIsRefusedByField) {
  const fs::path p = temp("geometry.nii");
  struct Case {
    std::function<void()> patchIt;
    std::string expect;
  };
  const std::int16_t sformOnly[2] = {0, 1}, qformOnly[2] = {1, 0};
  const float sheared[12] = {1, 0.5f, 0, 0, 0, 1, 0, 0, 0, 0, 1, 0}, nan[12] = {std::nanf(""), 0, 0, 0, 0, 1, 0, 0, 0, 0, 1, 0};
  const float outsideBall[3] = {0.9f, 0.9f, 0.9f}, zero = 0.0f, notANumber = std::nanf("");
  const std::int16_t badCode[2] = {77, 0};
  const Case cases[] = {
      {[&] { patch(p, 252, sformOnly, 4), patch(p, 280, sheared, 48); }, "srow_x/y/z: index axes 0 and 1 are not perpendicular"},
      {[&] { patch(p, 252, sformOnly, 4), patch(p, 280, nan, 48); }, "srow_x is not finite"},
      {[&] { patch(p, 252, qformOnly, 4), patch(p, 256, outsideBall, 12); }, "quatern_b/c/d lie outside the unit ball"},
      {[&] { patch(p, 252, qformOnly, 4), patch(p, 80, &zero, 4); }, "pixdim[1] = 0.000000 is not a voxel size"},
      {[&] { patch(p, 252, qformOnly, 4), patch(p, 84, &notANumber, 4); }, "pixdim[2] = nan is not a voxel size"},
      {[&] { patch(p, 252, badCode, 4); }, "qform_code = 77 is not a NIfTI code"},
  };
  for (const Case& c : cases) {
    writeNifti(p, {ramp({4, 4, 4}, VoxelType::UInt8, makeWorldFromIndex({2, 2, 2}, {0, 0, 0}))});
    c.patchIt();
    const std::string e = testdata::errorOf([&] { loadNifti(p, kLimit); });
    EXPECT_EQ(e.rfind(p.string() + ": ", 0), 0u) << e;
    EXPECT_NE(e.find(c.expect), std::string::npos) << e;
  }
  fs::remove(p);
}

// NIfTI-2 (read by tvcast; ITK 5.2 reads NIfTI-1 only) gives what ITK gives for the same image as
// NIfTI-1: nibabel writes both, with an oblique qform, an sform, and scaled int16 frames.
TEST(NiftiLoader, NiftiTwoReadsAsItsNiftiOneTwin) {
  const fs::path dir = fs::temp_directory_path() / "tvcast_nifti2";
  fs::remove_all(dir);
  fs::create_directories(dir);
  const std::string script = R"(
import sys, numpy as np, nibabel as nib
d = sys.argv[1]
data = (np.arange(4 * 3 * 2 * 3).reshape(4, 3, 2, 3) * 7 - 20).astype(np.int16)
c, s = np.cos(0.3), np.sin(0.3)
aff = np.array([[c * 1.5, -s * 2, 0, 10], [s * 1.5, c * 2, 0, -4], [0, 0, 2.5, 7], [0, 0, 0, 1.0]])
for name, kind in (("q", "qform"), ("s", "sform")):
    for cls, v in ((nib.Nifti1Image, 1), (nib.Nifti2Image, 2)):
        img = cls(data, None)
        img.header.set_data_dtype(np.int16)
        img.header.set_slope_inter(0.5, 3.0)
        if kind == "qform":
            img.header.set_qform(aff, code=1); img.header.set_sform(None, code=0)
        else:
            img.header.set_sform(aff, code=2); img.header.set_qform(None, code=0)
        img.header["pixdim"][4] = 2.0
        nib.save(img, f"{d}/{name}{v}.nii")
)";
  std::ofstream(dir / "make.py") << script;
  ASSERT_EQ(std::system(("/usr/bin/python3 " + (dir / "make.py").string() + " " + dir.string()).c_str()), 0);
  // The qform twins through ITK and through tvcast; the sform one (which ITK 5.2 refuses as not
  // orthonormal in float precision) against the affine itself, in LPS.
  const Sequence one = loadNifti(dir / "q1.nii", kLimit);
  const double c = std::cos(0.3), s = std::sin(0.3);
  const glm::dmat4 lps(glm::dvec4(-c * 1.5, -s * 1.5, 0, 0), glm::dvec4(s * 2, -c * 2, 0, 0), glm::dvec4(0, 0, 2.5, 0),
                       glm::dvec4(-10, 4, 7, 1));
  for (const char* name : {"q2.nii", "s2.nii"}) {
    const Sequence two = loadNifti(dir / name, kLimit);
    ASSERT_EQ(one.frameCount(), two.frameCount()) << name;
    EXPECT_TRUE(one.dims() == two.dims());
    EXPECT_EQ(one.type(), two.type());
    for (int col = 0; col < 4; ++col)
      for (int r = 0; r < 4; ++r) {
        EXPECT_NEAR(one.worldFromIndex()[col][r], two.worldFromIndex()[col][r], 1e-4) << name << col << r;
        EXPECT_NEAR(lps[col][r], two.worldFromIndex()[col][r], 1e-4) << name << col << r;
      }
    EXPECT_DOUBLE_EQ(one.timing()[1].start_s, two.timing()[1].start_s);
    for (int f = 0; f < one.frameCount(); ++f) {
      const Volume a = one.frame(f), b = two.frame(f);
      for (std::size_t i = 0; i < a.dims().count(); ++i) ASSERT_EQ(a.get(i), b.get(i)) << name << " frame " << f << " voxel " << i;
    }
  }
  fs::remove_all(dir);
}

// tvcast-mpi's windows: a process keeps its frames only, scans its share, and the voxel type and
// value range come from the combined summaries; a failed read still takes part in the combine.
TEST(NiftiLoader, AWindowKeepsItsFramesAndTakesTheCombinedRange) {
  std::vector<Volume> frames;
  for (int t = 0; t < 6; ++t) {
    Volume v({4, 3, 2}, VoxelType::Float32);
    for (std::size_t i = 0; i < v.dims().count(); ++i) v.set(i, double(t * 100 + int(i)) + 0.5);
    frames.push_back(v);
  }
  const fs::path p = temp("window.nii");
  writeNifti(p, frames);
  const Sequence whole = loadNifti(p, kLimit);
  for (std::size_t hold : {kHoldAll, std::size_t(100)}) {  // held, and streamed in chunks of one frame
    std::vector<ValueSummary> seen;
    FrameWindow w;
    w.framesOf = [](int n) { return WindowFrames{2, 3, 0, n / 2}; };  // keeps 2..3, scans 0..3
    w.combine = [&](const ValueSummary& mine) {
      seen.push_back(mine);
      return ValueSummary{-7.0, 1e4, false, false};  // as if others held lower and higher values
    };
    const Sequence s = loadNifti(p, kLimit, hold, &w);
    ASSERT_EQ(seen.size(), 1u);
    EXPECT_EQ(seen[0].lo, 0.5);    // the scan's frames 0..3
    EXPECT_EQ(seen[0].hi, 323.5);
    EXPECT_FALSE(seen[0].integral);
    EXPECT_EQ(s.frameCount(), 6);
    EXPECT_EQ(s.valueRange().lo, -7.0);
    EXPECT_EQ(s.valueRange().hi, 1e4);
    for (int t = 2; t <= 3; ++t) EXPECT_EQ(s.frame(t).get(5), whole.frame(t).get(5));
    const std::string e = testdata::errorOf([&] { s.frame(4); });
    EXPECT_NE(e.find("window.nii: frame 4 is not among the frames this process reads (2..3)"), std::string::npos) << e;
  }
  // A NaN in a scanned frame: this process's error, after a combine that says it failed.
  frames[1].data<float>()[3] = std::nanf("");
  writeNifti(p, frames);
  std::vector<ValueSummary> seen;
  FrameWindow w;
  w.framesOf = [](int) { return WindowFrames{2, 3, 0, 3}; };
  w.combine = [&](const ValueSummary& mine) { return seen.push_back(mine), mine; };
  const std::string e = testdata::errorOf([&] { loadNifti(p, kLimit, kHoldAll, &w); });
  EXPECT_NE(e.find("window.nii: voxel 3 of frame 1 is NaN or infinite"), std::string::npos) << e;
  ASSERT_EQ(seen.size(), 1u);
  EXPECT_TRUE(seen[0].failed);
  // A window too large for the memory limit: refused, after a combine that says so (windows differ,
  // so the other processes must not wait).
  seen.clear();
  const std::string big = testdata::errorOf([&] { loadNifti(p, 150, kHoldAll, &w); });
  EXPECT_NE(big.find("window.nii: dims 4x3x2x6 need"), std::string::npos) << big;
  ASSERT_EQ(seen.size(), 1u);
  EXPECT_TRUE(seen[0].failed);
  // Outside every range it reads, the NaN is another process's: this one loads.
  w.framesOf = [](int) { return WindowFrames{2, 3, 2, 5}; };
  EXPECT_EQ(loadNifti(p, kLimit, kHoldAll, &w).frame(3).get(0), whole.frame(3).get(0));
  fs::remove(p);
}

TEST(NiftiLoader, AWindowOfAFrameListReadsOnlyItsFilesAndTakesTheWidestType) {
  std::vector<fs::path> files;
  for (int t = 0; t < 4; ++t) {
    Volume v({3, 2, 2}, VoxelType::UInt8);
    for (std::size_t i = 0; i < v.dims().count(); ++i) v.set(i, double(10 * t + int(i)));
    files.push_back(temp("list" + std::to_string(t) + ".nii"));
    writeNifti(files.back(), {v});
  }
  const Sequence whole = loadNiftiFrames(files, kLimit);
  fs::remove(files[3]);  // beyond the window: never read
  std::vector<ValueSummary> seen;
  FrameWindow w;
  w.framesOf = [](int) { return WindowFrames{1, 2, 0, 1}; };
  w.combine = [&](const ValueSummary& mine) {
    seen.push_back(mine);
    return ValueSummary{mine.lo, 400.0, true, false, int(VoxelType::Float32)};  // another process's frames are wider
  };
  const Sequence s = loadNiftiFrames(files, kLimit, kHoldAll, &w);
  ASSERT_EQ(seen.size(), 1u);
  EXPECT_EQ(seen[0].widestType, int(VoxelType::UInt8));
  EXPECT_EQ(seen[0].lo, 0.0);
  EXPECT_EQ(seen[0].hi, 31.0);  // files 0..2
  EXPECT_EQ(s.type(), VoxelType::Float32);
  EXPECT_EQ(s.valueRange().hi, 400.0);
  EXPECT_EQ(s.frame(2).get(4), whole.frame(2).get(4));
  EXPECT_NE(testdata::errorOf([&] { s.frame(0); }).find("frame 0 is not among the frames this process reads (1..2)"),
            std::string::npos);
  for (int t = 0; t < 3; ++t) fs::remove(files[std::size_t(t)]);
}
