#include "nifti_data_check.h"

#include <zlib.h>

#include <cmath>
#include <cstdint>
#include <cstring>
#include <memory>
#include <vector>

#include "core/json_object.h"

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
}  // namespace

double checkNiftiData(const std::filesystem::path& file) {
  std::unique_ptr<gzFile_s, int (*)(gzFile)> in(gzopen(file.string().c_str(), "rb"), gzclose);
  if (!in) fail(file, "cannot open");
  unsigned char h[348];
  if (gzread(in.get(), h, sizeof h) != int(sizeof h)) fail(file, "shorter than a NIfTI-1 header (348 bytes)");
  const bool swap = get<std::int32_t>(h, 0, false) != 348;
  if (get<std::int32_t>(h, 0, swap) != 348) fail(file, "sizeof_hdr is not 348: not a NIfTI-1 file");
  if (std::memcmp(h + 344, "n+1", 4) != 0 && std::memcmp(h + 344, "ni1", 4) != 0)
    fail(file, "magic is not \"n+1\": not a single-file NIfTI-1 image");
  std::uint64_t nvox = 1;
  const int nd = get<std::int16_t>(h, 40, swap);
  if (nd < 1 || nd > 7) fail(file, "dim[0] = " + std::to_string(nd) + " is out of range 1..7");
  for (int a = 1; a <= nd; ++a) {
    const int n = get<std::int16_t>(h, 40 + 2 * std::size_t(a), swap);
    if (n < 1) fail(file, "dim[" + std::to_string(a) + "] = " + std::to_string(n) + " is not positive");
    nvox *= std::uint64_t(n);
  }
  const int datatype = get<std::int16_t>(h, 70, swap), bitpix = get<std::int16_t>(h, 72, swap);
  const float voxOffset = get<float>(h, 108, swap);
  if (bitpix <= 0 || bitpix % 8) fail(file, "bitpix = " + std::to_string(bitpix) + " is not a whole number of bytes");
  if (!(voxOffset >= 348)) fail(file, "vox_offset is below the header's end");
  const std::size_t bytes = std::size_t(bitpix / 8);
  // Skip to the voxels, then read them in chunks.
  std::vector<unsigned char> buf(1 << 20);
  std::size_t skip = std::size_t(voxOffset) - sizeof h;
  while (skip > 0) {
    const int n = gzread(in.get(), buf.data(), unsigned(std::min(skip, buf.size())));
    if (n <= 0) fail(file, "truncated before its voxel data (vox_offset " + std::to_string(voxOffset) + ")");
    skip -= std::size_t(n);
  }
  const std::uint64_t total = nvox * bytes;
  std::uint64_t done = 0;
  const bool isFloat = datatype == 16, isDouble = datatype == 64;
  while (done < total) {
    const unsigned want = unsigned(std::min<std::uint64_t>(total - done, buf.size()));
    const int n = gzread(in.get(), buf.data(), want);
    if (n < 0) {
      int err = 0;
      fail(file, std::string("corrupt compressed data: ") + gzerror(in.get(), &err));
    }
    if (n == 0)
      fail(file, "truncated: the header promises " + std::to_string(total) + " bytes of voxel data, the file holds " +
                     std::to_string(done));
    if ((isFloat || isDouble) && (done % bytes) == 0 && std::size_t(n) % bytes == 0) {
      for (std::size_t i = 0; i < std::size_t(n); i += bytes) {
        const double v = isFloat ? double(get<float>(buf.data(), i, swap)) : get<double>(buf.data(), i, swap);
        if (!std::isfinite(v))
          fail(file, "voxel " + std::to_string((done + i) / bytes) + " is NaN or infinite: tvcast refuses such data");
      }
    }
    done += std::uint64_t(n);
  }
  int err = 0;
  gzerror(in.get(), &err);
  if (err != Z_OK && err != Z_STREAM_END) fail(file, "corrupt compressed data");
  switch (h[123] & 0x38) {  // xyzt_units, time part
    case 16: return 1e-3;   // NIFTI_UNITS_MSEC
    case 24: return 1e-6;   // NIFTI_UNITS_USEC
    default: return 1.0;    // NIFTI_UNITS_SEC, or unset
  }
}

}  // namespace tvcast
