#include "nifti_data_check.h"

#include <zlib.h>

#include <cmath>
#include <cstdint>
#include <cstring>
#include <memory>
#include <vector>

#include "core/json_object.h"
#include "core/volume.h"

namespace tvcast {

namespace {
[[noreturn]] void fail(const std::filesystem::path& file, const std::string& what) {
  throw InputError(file.string() + ": " + what);
}

template <class T>
T get(const unsigned char* h, std::size_t offset, bool swap) {
  unsigned char b[sizeof(T)];
  std::memcpy(b, h + offset, sizeof(T));
  if (swap)
    for (std::size_t i = 0; i < sizeof(T) / 2; ++i) std::swap(b[i], b[sizeof(T) - 1 - i]);
  T v;
  std::memcpy(&v, b, sizeof(T));
  return v;
}

using GzFile = std::unique_ptr<gzFile_s, int (*)(gzFile)>;

NiftiRawHeader readHeader(const std::filesystem::path& file, gzFile in) {
  unsigned char h[540];
  const int got = gzread(in, h, 348);
  if (got != 348) fail(file, "shorter than a NIfTI header (348 bytes)");
  NiftiRawHeader r;
  const std::int32_t size = get<std::int32_t>(h, 0, false);
  r.swap = size != 348 && size != 540;
  const std::int32_t s = get<std::int32_t>(h, 0, r.swap);
  if (s == 540) {
    if (gzread(in, h + 348, 540 - 348) != 540 - 348) fail(file, "shorter than a NIfTI-2 header (540 bytes)");
    r.version = 2;
    r.headerBytes = 540;
    if (std::memcmp(h + 4, "n+2", 4) != 0 && std::memcmp(h + 4, "ni2", 4) != 0)
      fail(file, "magic is not \"n+2\": not a NIfTI-2 image");
    r.datatype = get<std::int16_t>(h, 12, r.swap);
    r.bitpix = get<std::int16_t>(h, 14, r.swap);
    for (int i = 0; i < 8; ++i) r.dim[i] = get<std::int64_t>(h, 16 + 8 * std::size_t(i), r.swap);
    for (int i = 0; i < 8; ++i) r.pixdim[i] = get<double>(h, 104 + 8 * std::size_t(i), r.swap);
    r.voxOffset = double(get<std::int64_t>(h, 168, r.swap));
    r.qformCode = get<std::int32_t>(h, 344, r.swap);
    r.sformCode = get<std::int32_t>(h, 348, r.swap);
    for (int i = 0; i < 3; ++i) r.quatern[i] = get<double>(h, 352 + 8 * std::size_t(i), r.swap);
    for (int i = 0; i < 3; ++i) r.qoffset[i] = get<double>(h, 376 + 8 * std::size_t(i), r.swap);
    for (int row = 0; row < 3; ++row)
      for (int c = 0; c < 4; ++c) r.srow[row][c] = get<double>(h, 400 + 32 * std::size_t(row) + 8 * std::size_t(c), r.swap);
    r.xyztUnits = get<std::int32_t>(h, 500, r.swap);
    r.sclSlope = get<double>(h, 176, r.swap);
    r.sclInter = get<double>(h, 184, r.swap);
    return r;
  }
  if (s != 348) fail(file, "sizeof_hdr is neither 348 (NIfTI-1) nor 540 (NIfTI-2): not a NIfTI file");
  if (std::memcmp(h + 344, "n+1", 4) != 0 && std::memcmp(h + 344, "ni1", 4) != 0)
    fail(file, "magic is not \"n+1\": not a single-file NIfTI-1 image");
  r.datatype = get<std::int16_t>(h, 70, r.swap);
  r.bitpix = get<std::int16_t>(h, 72, r.swap);
  for (int i = 0; i < 8; ++i) r.dim[i] = get<std::int16_t>(h, 40 + 2 * std::size_t(i), r.swap);
  for (int i = 0; i < 8; ++i) r.pixdim[i] = get<float>(h, 76 + 4 * std::size_t(i), r.swap);
  r.voxOffset = get<float>(h, 108, r.swap);
  r.qformCode = get<std::int16_t>(h, 252, r.swap);
  r.sformCode = get<std::int16_t>(h, 254, r.swap);
  for (int i = 0; i < 3; ++i) r.quatern[i] = get<float>(h, 256 + 4 * std::size_t(i), r.swap);
  for (int i = 0; i < 3; ++i) r.qoffset[i] = get<float>(h, 268 + 4 * std::size_t(i), r.swap);
  for (int row = 0; row < 3; ++row)
    for (int c = 0; c < 4; ++c) r.srow[row][c] = get<float>(h, 280 + 16 * std::size_t(row) + 4 * std::size_t(c), r.swap);
  r.xyztUnits = h[123];
  r.sclSlope = get<float>(h, 112, r.swap);
  r.sclInter = get<float>(h, 116, r.swap);
  return r;
}

// The voxel count; dims, bitpix and vox_offset checked.
std::uint64_t checkLayout(const std::filesystem::path& file, const NiftiRawHeader& r) {
  const std::int64_t nd = r.dim[0];
  if (nd < 1 || nd > 7) fail(file, "dim[0] = " + std::to_string(nd) + " is out of range 1..7");
  std::uint64_t nvox = 1;
  for (int a = 1; a <= nd; ++a) {
    if (r.dim[a] < 1 || r.dim[a] > (std::int64_t(1) << 31))
      fail(file, "dim[" + std::to_string(a) + "] = " + std::to_string(r.dim[a]) + " is not a size");
    nvox *= std::uint64_t(r.dim[a]);
    if (nvox > (std::uint64_t(1) << 48)) fail(file, "dim[1..dim[0]] multiply to more voxels than any image has");
  }
  if (r.bitpix <= 0 || r.bitpix % 8 || r.bitpix > 256)
    fail(file, "bitpix = " + std::to_string(r.bitpix) + " is not a whole number of bytes");
  if (!(r.voxOffset >= double(r.headerBytes)) || !(r.voxOffset < 1e12)) fail(file, "vox_offset is not past the header's end");
  return nvox;
}

void checkGeometry(const std::filesystem::path& file, const NiftiRawHeader& r) {
  auto finite = [](const double* v, int n) {
    for (int i = 0; i < n; ++i)
      if (!std::isfinite(v[i])) return false;
    return true;
  };
  if (r.qformCode < 0 || r.qformCode > 5) fail(file, "qform_code = " + std::to_string(r.qformCode) + " is not a NIfTI code (0..5)");
  if (r.sformCode < 0 || r.sformCode > 5) fail(file, "sform_code = " + std::to_string(r.sformCode) + " is not a NIfTI code (0..5)");
  const int spatial = int(std::min<std::int64_t>(r.dim[0], 3));
  // pixdim gives the voxel size unless only the sform does.
  // (ITK's orientation code does not return on absurd magnitudes: they are refused here, as
  // geometryProblem refuses them after it.)
  if (r.qformCode > 0 || r.sformCode == 0)
    for (int a = 1; a <= spatial; ++a)
      if (!std::isfinite(r.pixdim[a]) || !(r.pixdim[a] >= kMinVoxel_mm && r.pixdim[a] <= kMaxVoxel_mm))
        fail(file, "pixdim[" + std::to_string(a) + "] = " + std::to_string(r.pixdim[a]) +
                       " is not a voxel size (tvcast takes 1e-4 to 1e4 mm)");
  if (r.dim[0] >= 4 && (!std::isfinite(r.pixdim[4]) || r.pixdim[4] < 0))
    fail(file, "pixdim[4] = " + std::to_string(r.pixdim[4]) + " is not a frame duration");
  if (r.qformCode > 0) {
    if (!finite(r.quatern, 3)) fail(file, "quatern_b/c/d are not finite");
    const double b = r.quatern[0], c = r.quatern[1], d = r.quatern[2];
    if (b * b + c * c + d * d > 1.0 + 1e-5) fail(file, "quatern_b/c/d lie outside the unit ball: not a rotation");
    if (!finite(r.qoffset, 3)) fail(file, "qoffset_x/y/z are not finite");
    for (int a = 0; a < 3; ++a)
      if (std::abs(r.qoffset[a]) > kMaxOrigin_mm) fail(file, "qoffset_x/y/z place the grid more than 1e6 mm (1 km) away");
    if (!std::isfinite(r.pixdim[0])) fail(file, "pixdim[0] (qfac) is not finite");
  }
  if (r.sformCode > 0) {
    for (int row = 0; row < 3; ++row)
      if (!finite(r.srow[row], 4)) fail(file, std::string("srow_") + char('x' + row) + " is not finite");
    double col[3][3], len[3];
    for (int a = 0; a < 3; ++a) {
      for (int row = 0; row < 3; ++row) col[a][row] = r.srow[row][a];
      len[a] = std::sqrt(col[a][0] * col[a][0] + col[a][1] * col[a][1] + col[a][2] * col[a][2]);
      if (!(len[a] > 0)) fail(file, "srow_x/y/z: index axis " + std::to_string(a) + " has zero length (a singular sform)");
      if (!(len[a] >= kMinVoxel_mm && len[a] <= kMaxVoxel_mm))
        fail(file, "srow_x/y/z: index axis " + std::to_string(a) + " makes voxels " + std::to_string(len[a]) +
                       " mm long (tvcast takes 1e-4 to 1e4 mm)");
      if (std::abs(r.srow[a][3]) > kMaxOrigin_mm) fail(file, "srow_x/y/z place the grid more than 1e6 mm (1 km) away");
    }
    for (int a = 0; a < 3; ++a)
      for (int b = a + 1; b < 3; ++b) {
        const double cosine = (col[a][0] * col[b][0] + col[a][1] * col[b][1] + col[a][2] * col[b][2]) / (len[a] * len[b]);
        if (std::abs(cosine) > 1e-3)
          fail(file, "srow_x/y/z: index axes " + std::to_string(a) + " and " + std::to_string(b) +
                         " are not perpendicular (a sheared or singular sform, which ITK would make up a rotation for)");
      }
  }
}

}  // namespace

NiftiRawHeader readNiftiRawHeader(const std::filesystem::path& file) {
  std::error_code ec;
  if (!std::filesystem::exists(file, ec)) fail(file, "no such file");
  if (std::filesystem::is_directory(file, ec)) fail(file, "is a folder, not a NIfTI file");
  GzFile in(gzopen(file.string().c_str(), "rb"), gzclose);
  if (!in) fail(file, "cannot open");
  const NiftiRawHeader r = readHeader(file, in.get());
  checkLayout(file, r);
  checkGeometry(file, r);
  return r;
}

double checkNiftiData(const std::filesystem::path& file, int firstFrame, int lastFrame) {
  GzFile in(gzopen(file.string().c_str(), "rb"), gzclose);
  if (!in) fail(file, "cannot open");
  const NiftiRawHeader r = readHeader(file, in.get());
  const std::uint64_t nvox = checkLayout(file, r);
  const std::size_t bytes = std::size_t(r.bitpix / 8);
  // The frames' voxels: frames t0..t1 of the 4D file (its 5th and higher dims, when any, count as frames).
  const std::uint64_t perFrame = std::uint64_t(std::max<std::int64_t>(r.dim[1], 1)) * std::uint64_t(std::max<std::int64_t>(r.dim[2], 1)) *
                                 std::uint64_t(std::max<std::int64_t>(r.dim[3], 1));
  const std::uint64_t frames = nvox / perFrame;
  const std::uint64_t t0 = std::uint64_t(std::max(firstFrame, 0));
  const std::uint64_t t1 = std::min<std::uint64_t>(std::uint64_t(std::max(lastFrame, 0)), frames - 1);
  const bool none = lastFrame < firstFrame || t0 > t1;
  const std::uint64_t first = none ? 0 : t0 * perFrame, total = none ? 0 : (t1 + 1 - t0) * perFrame * bytes;
  // Skip to the voxels (a seek in a .nii, a decompression in a .nii.gz), then read them in chunks.
  std::vector<unsigned char> buf(1 << 20);
  std::uint64_t skip = std::uint64_t(r.voxOffset) - r.headerBytes + first * bytes;
  while (skip > 0) {
    const int n = gzread(in.get(), buf.data(), unsigned(std::min<std::uint64_t>(skip, buf.size())));
    if (n <= 0) fail(file, "truncated before the voxel data of frame " + std::to_string(t0) + " (vox_offset " + std::to_string(r.voxOffset) + ")");
    skip -= std::uint64_t(n);
  }
  auto voxel = [&](std::uint64_t i) {
    const std::uint64_t v = first + i;
    return frames > 1 ? "voxel " + std::to_string(v % perFrame) + " of frame " + std::to_string(v / perFrame) : "voxel " + std::to_string(v);
  };
  std::uint64_t done = 0;
  const bool isFloat = r.datatype == 16, isDouble = r.datatype == 64;
  while (done < total) {
    const unsigned want = unsigned(std::min<std::uint64_t>(total - done, buf.size()));
    const int n = gzread(in.get(), buf.data(), want);
    if (n < 0) {
      int err = 0;
      fail(file, std::string("corrupt compressed data: ") + gzerror(in.get(), &err));
    }
    if (n == 0)
      fail(file, "truncated: the header promises " + std::to_string(nvox * bytes) + " bytes of voxel data, the file holds " +
                     std::to_string(first * bytes + done));
    if ((isFloat || isDouble) && (done % bytes) == 0 && std::size_t(n) % bytes == 0) {
      for (std::size_t i = 0; i < std::size_t(n); i += bytes) {
        const double v = isFloat ? double(get<float>(buf.data(), i, r.swap)) : get<double>(buf.data(), i, r.swap);
        if (!std::isfinite(v)) fail(file, voxel((done + i) / bytes) + " is NaN or infinite: tvcast refuses such data");
      }
    }
    done += std::uint64_t(n);
  }
  int err = 0;
  gzerror(in.get(), &err);
  if (err != Z_OK && err != Z_STREAM_END) fail(file, "corrupt compressed data");
  switch (r.xyztUnits & 0x38) {  // time part
    case 16: return 1e-3;   // NIFTI_UNITS_MSEC
    case 24: return 1e-6;   // NIFTI_UNITS_USEC
    default: return 1.0;    // NIFTI_UNITS_SEC, or unset
  }
}

}  // namespace tvcast
