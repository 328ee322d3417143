#include "nifti2_reader.h"

#include <zlib.h>

#include <cmath>
#include <cstring>
#include <memory>

#include "core/json_object.h"

namespace tvcast {

namespace {

[[noreturn]] void fail(const std::filesystem::path& file, const std::string& what) { throw InputError(file.string() + ": " + what); }

// NIfTI datatype codes tvcast reads: bytes per voxel, 0 for the others.
std::size_t bytesOf(int datatype) {
  switch (datatype) {
    case 2: case 256: return 1;             // uint8, int8
    case 4: case 512: return 2;             // int16, uint16
    case 8: case 768: case 16: return 4;    // int32, uint32, float32
    case 64: case 1024: case 1280: return 8;  // float64, int64, uint64
    default: return 0;
  }
}

template <class T>
double as(const unsigned char* p, bool swap) {
  unsigned char b[sizeof(T)];
  std::memcpy(b, p, sizeof(T));
  if (swap)
    for (std::size_t i = 0; i < sizeof(T) / 2; ++i) std::swap(b[i], b[sizeof(T) - 1 - i]);
  T v;
  std::memcpy(&v, b, sizeof(T));
  return double(v);
}

double valueAt(const unsigned char* p, int datatype, bool swap) {
  switch (datatype) {
    case 2: return as<std::uint8_t>(p, swap);
    case 256: return as<std::int8_t>(p, swap);
    case 4: return as<std::int16_t>(p, swap);
    case 512: return as<std::uint16_t>(p, swap);
    case 8: return as<std::int32_t>(p, swap);
    case 768: return as<std::uint32_t>(p, swap);
    case 16: return as<float>(p, swap);
    case 64: return as<double>(p, swap);
    case 1024: return as<std::int64_t>(p, swap);
    default: return as<std::uint64_t>(p, swap);
  }
}

}  // namespace

bool nifti2IntegerType(const NiftiRawHeader& h) { return h.datatype != 16 && h.datatype != 64; }
bool nifti2ByteType(const NiftiRawHeader& h) { return h.datatype == 2; }

glm::dmat4 nifti2WorldFromIndex(const NiftiRawHeader& h) {
  glm::dmat4 ras(1.0);  // column-major: ras[c][r]
  if (h.sformCode > 0) {
    for (int r = 0; r < 3; ++r)
      for (int c = 0; c < 4; ++c) ras[c][r] = h.srow[r][c];
  } else if (h.qformCode > 0) {
    const double b = h.quatern[0], c = h.quatern[1], d = h.quatern[2];
    const double a = std::sqrt(std::max(0.0, 1.0 - (b * b + c * c + d * d)));
    const glm::dmat3 R(glm::dvec3(a * a + b * b - c * c - d * d, 2 * (b * c + a * d), 2 * (b * d - a * c)),
                       glm::dvec3(2 * (b * c - a * d), a * a + c * c - b * b - d * d, 2 * (c * d + a * b)),
                       glm::dvec3(2 * (b * d + a * c), 2 * (c * d - a * b), a * a + d * d - c * c - b * b));
    const double qfac = h.pixdim[0] < 0 ? -1.0 : 1.0;
    const glm::dvec3 s(h.pixdim[1], h.pixdim[2], qfac * h.pixdim[3]);
    for (int col = 0; col < 3; ++col) ras[col] = glm::dvec4(R[col] * s[col], 0.0);
    ras[3] = glm::dvec4(h.qoffset[0], h.qoffset[1], h.qoffset[2], 1.0);
  } else {
    for (int a = 0; a < 3; ++a) ras[a][a] = h.pixdim[a + 1] > 0 ? h.pixdim[a + 1] : 1.0;
  }
  const glm::dmat4 lpsFromRas = glm::dmat4(glm::dvec4(-1, 0, 0, 0), glm::dvec4(0, -1, 0, 0), glm::dvec4(0, 0, 1, 0),
                                           glm::dvec4(0, 0, 0, 1));
  return lpsFromRas * ras;
}

std::vector<float> readNifti2Frames(const std::filesystem::path& file, const NiftiRawHeader& h, int f0, int n) {
  const std::size_t bytes = bytesOf(h.datatype);
  if (bytes == 0 || bytes * 8 != std::size_t(h.bitpix))
    fail(file, "datatype " + std::to_string(h.datatype) + " (bitpix " + std::to_string(h.bitpix) +
                   ") is not a scalar voxel type tvcast reads");
  std::size_t perFrame = 1;
  for (int a = 1; a <= std::min<std::int64_t>(h.dim[0], 3); ++a) perFrame *= std::size_t(h.dim[a]);
  std::unique_ptr<gzFile_s, int (*)(gzFile)> in(gzopen(file.string().c_str(), "rb"), gzclose);
  if (!in) fail(file, "cannot open");
  const double slope = std::isfinite(h.sclSlope) && h.sclSlope != 0 ? h.sclSlope : 1.0;
  const double inter = std::isfinite(h.sclSlope) && h.sclSlope != 0 && std::isfinite(h.sclInter) ? h.sclInter : 0.0;
  const z_off_t start = z_off_t(h.voxOffset) + z_off_t(std::size_t(f0) * perFrame * bytes);
  if (gzseek(in.get(), start, SEEK_SET) != start) fail(file, "truncated before the voxels of frame " + std::to_string(f0));
  std::vector<float> out(perFrame * std::size_t(n));
  std::vector<unsigned char> buf(bytes * 65536);
  std::size_t done = 0;
  while (done < out.size()) {
    const std::size_t count = std::min<std::size_t>(out.size() - done, 65536);
    if (gzread(in.get(), buf.data(), unsigned(count * bytes)) != int(count * bytes))
      fail(file, "truncated: the header promises more voxel data than the file holds");
    for (std::size_t i = 0; i < count; ++i)
      out[done + i] = float(valueAt(buf.data() + i * bytes, h.datatype, h.swap) * slope + inter);
    done += count;
  }
  return out;
}

}  // namespace tvcast
