// Seeds for fuzz_nifti, written by tvcast itself (no image is committed): NIfTI-1 files of a few
// voxels (uint8 3D, uint16 4D, float with a rotation), a NIfTI-2 one, and the header that once
// hung ITK (an sform offset of -1.7e38), made from the uint8 one.
#include <cstring>
#include <fstream>

#include "core/volume.h"
#include "fuzz_target.h"
#include "nifti_writer.h"

namespace tvcast::fuzz {

void writeSeeds(const std::filesystem::path& dir) {
  namespace fs = std::filesystem;
  fs::create_directories(dir);
  Volume u8(Dims{2, 3, 4}, VoxelType::UInt8, makeWorldFromIndex({2, 2, 2}, {0, 0, 0}));
  for (std::size_t i = 0; i < u8.dims().count(); ++i) u8.set(i, double(i));
  writeNifti(dir / "u8_3d.nii", {u8});
  Volume u16(Dims{2, 2, 2}, VoxelType::UInt16, makeWorldFromIndex({1.5, 1.2, 2}, {10, -3, 4}));
  std::vector<Volume> frames;
  for (int f = 0; f < 3; ++f) {
    for (std::size_t i = 0; i < u16.dims().count(); ++i) u16.set(i, double(i * 7 + f));
    frames.push_back(u16);
  }
  writeNifti(dir / "u16_4d.nii", frames, 2.5);
  const glm::dmat3 rot(glm::dvec3(0.8, 0.6, 0), glm::dvec3(-0.6, 0.8, 0), glm::dvec3(0, 0, 1));
  Volume f32(Dims{3, 3, 3}, VoxelType::Float32, makeWorldFromIndex({1, 1, 3}, {0, 0, 0}, rot));
  for (std::size_t i = 0; i < f32.dims().count(); ++i) f32.set(i, -1.0 + double(i) / 13.0);
  writeNifti(dir / "f32_rotated.nii", {f32});
  // The uint8 file with sform_code 2 and srow_x's offset -1.7e38.
  {
    std::ifstream in(dir / "u8_3d.nii", std::ios::binary);
    std::string b((std::istreambuf_iterator<char>(in)), {});
    const std::int16_t codes[2] = {0, 2};
    const float srow[12] = {1, 0, 0, -1.7014118e38f, 0, 1, 0, 0, 0, 0, 3, 0};
    std::memcpy(b.data() + 252, codes, sizeof codes);
    std::memcpy(b.data() + 280, srow, sizeof srow);
    std::ofstream(dir / "sform_offset_1e38.nii", std::ios::binary) << b;
  }
  // A NIfTI-2 header (540 bytes, "n+2") of a 2x2x2 uint8 image.
  std::string h(544, '\0');
  auto put = [&](std::size_t at, const auto v) { std::memcpy(h.data() + at, &v, sizeof v); };
  put(0, std::int32_t(540));
  std::memcpy(h.data() + 4, "n+2\0\r\n\032\n", 8);
  put(12, std::int16_t(2));
  put(14, std::int16_t(8));
  const std::int64_t dims[8] = {3, 2, 2, 2, 1, 1, 1, 1};
  std::memcpy(h.data() + 16, dims, sizeof dims);
  const double pixdim[8] = {1, 1, 1, 1, 1, 1, 1, 1};
  std::memcpy(h.data() + 104, pixdim, sizeof pixdim);
  put(168, std::int64_t(544));
  h += std::string("\1\2\3\4\5\6\7\10", 8);
  std::ofstream(dir / "u8_nifti2.nii", std::ios::binary) << h;
}

}  // namespace tvcast::fuzz
