#include "array_source.h"

#include <cmath>
#include <cstring>
#include <limits>
#include <memory>
#include <stdexcept>

namespace py = pybind11;

namespace tvcast::python {

namespace {

[[noreturn]] void bad(const std::string& what) { throw std::invalid_argument(what); }

// The array kept alive while any copy of the sequence lives; released under the GIL, since the
// sequence's copies may die on a thread that does not hold it.
struct PinnedArray {
  py::object array;
  const char* base = nullptr;
  char kind = 'f';                 // numpy's dtype kind: 'b', 'u', 'i' or 'f'
  std::size_t itemsize = 4;
  std::ptrdiff_t strides[4] = {};  // bytes, per axis x, y, z, t
  Dims dims;
  ~PinnedArray() {
    if (!Py_IsInitialized()) {
      array.release();  // the interpreter is gone: nothing left to release to
      return;
    }
    py::gil_scoped_acquire gil;
    array = py::object();
  }

  // Element (i, j, k) of frame t, as a double.
  double at(int i, int j, int k, int t) const {
    const char* p = base + strides[0] * i + strides[1] * j + strides[2] * k + strides[3] * t;
    switch (kind) {
      case 'b': return *reinterpret_cast<const bool*>(p) ? 1.0 : 0.0;
      case 'u':
        switch (itemsize) {
          case 1: return *reinterpret_cast<const std::uint8_t*>(p);
          case 2: return *reinterpret_cast<const std::uint16_t*>(p);
          case 4: return *reinterpret_cast<const std::uint32_t*>(p);
          default: return double(*reinterpret_cast<const std::uint64_t*>(p));
        }
      case 'i':
        switch (itemsize) {
          case 1: return *reinterpret_cast<const std::int8_t*>(p);
          case 2: return *reinterpret_cast<const std::int16_t*>(p);
          case 4: return *reinterpret_cast<const std::int32_t*>(p);
          default: return double(*reinterpret_cast<const std::int64_t*>(p));
        }
      default: return itemsize == 4 ? double(*reinterpret_cast<const float*>(p)) : *reinterpret_cast<const double*>(p);
    }
  }
};

std::shared_ptr<PinnedArray> pin(const py::array& data) {
  if (data.ndim() != 3 && data.ndim() != 4)
    bad("data: expected a 3D (x, y, z) or 4D (x, y, z, t) array, got " + std::to_string(data.ndim()) + " dimensions");
  auto p = std::make_shared<PinnedArray>();
  const py::dtype dt = data.dtype();
  p->kind = dt.kind();
  p->itemsize = std::size_t(dt.itemsize());
  const bool known = (p->kind == 'b' && p->itemsize == 1) ||
                     ((p->kind == 'u' || p->kind == 'i') && (p->itemsize == 1 || p->itemsize == 2 || p->itemsize == 4 || p->itemsize == 8)) ||
                     (p->kind == 'f' && (p->itemsize == 4 || p->itemsize == 8));
  if (!known) bad("data: expected numbers (bool, integers, float32 or float64), got dtype " + py::str(py::handle(dt)).cast<std::string>());
  if (!dt.attr("isnative").cast<bool>()) bad("data: expected native byte order (use data.astype(data.dtype.newbyteorder('=')))");
  long long count = 1;
  const char* axes[4] = {"x", "y", "z", "t"};
  int sides[4] = {1, 1, 1, 1};
  for (py::ssize_t a = 0; a < data.ndim(); ++a) {
    const py::ssize_t n = data.shape(a);
    if (n < 1 || n > (1 << 16)) bad(std::string("data: axis ") + axes[a] + " has " + std::to_string(n) + " elements (expected 1 to 65536)");
    sides[a] = int(n);
    p->strides[a] = data.strides(a);
    if (a < 3) count *= n;
  }
  if (count > (1LL << 31)) bad("data: " + std::to_string(count) + " voxels per frame is more than a frame can hold (2^31)");
  p->dims = Dims{sides[0], sides[1], sides[2]};
  p->base = static_cast<const char*>(data.data());
  p->array = data;
  return p;
}

// Value range over every frame; refuses NaN and infinities (and float64 beyond float32's range,
// which float32 would make infinite), naming the first such voxel.
ValueRange scan(const PinnedArray& a, int frames, bool& integral) {
  ValueRange r{std::numeric_limits<double>::infinity(), -std::numeric_limits<double>::infinity()};
  integral = a.kind != 'f';
  const double kFloatMax = double(std::numeric_limits<float>::max());
  for (int t = 0; t < frames; ++t)
    for (int k = 0; k < a.dims.z; ++k)
      for (int j = 0; j < a.dims.y; ++j)
        for (int i = 0; i < a.dims.x; ++i) {
          double v = a.at(i, j, k, t);
          if (a.kind == 'f') {
            if (!std::isfinite(v) || std::abs(v) > kFloatMax)
              bad("data: value " + std::to_string(v) + " at voxel (" + std::to_string(i) + ", " + std::to_string(j) + ", " +
                  std::to_string(k) + ") of frame " + std::to_string(t) + " is not a finite float32 (NaN, infinite or too large)");
            v = double(float(v));
          }
          r.lo = std::min(r.lo, v);
          r.hi = std::max(r.hi, v);
        }
  return r;
}

// LPS worldFromIndex from a RAS+ affine (rows as numpy gives them).
glm::dmat4 lpsFromRasAffine(const py::array& affine) {
  if (affine.ndim() != 2 || affine.shape(0) != 4 || affine.shape(1) != 4)
    bad("affine: expected a 4x4 array (index to RAS+ mm, as nibabel's img.affine)");
  const py::array_t<double, py::array::forcecast> a(affine);
  const auto v = a.unchecked<2>();
  glm::dmat4 m(1.0);
  for (int r = 0; r < 4; ++r)
    for (int c = 0; c < 4; ++c) {
      if (!std::isfinite(v(r, c))) bad("affine: entry [" + std::to_string(r) + ", " + std::to_string(c) + "] is not finite");
      m[c][r] = (r < 2 ? -1.0 : 1.0) * v(r, c);  // RAS+ to LPS: x and y negated
    }
  if (v(3, 0) != 0.0 || v(3, 1) != 0.0 || v(3, 2) != 0.0 || v(3, 3) != 1.0) bad("affine: the last row must be [0, 0, 0, 1]");
  if (const std::string why = geometryProblem(m); !why.empty()) bad("affine: it cannot place voxels in a body: " + why);
  return m;
}

std::vector<FrameTiming> timingOf(int frames, const std::optional<std::vector<double>>& starts,
                                  const std::optional<std::vector<double>>& durations) {
  if (!starts && !durations) return uniformTiming(frames);
  std::vector<double> s = starts.value_or(std::vector<double>{});
  if (!starts) {  // durations only: frames back to back from 0
    double t = 0;
    for (double d : *durations) s.push_back(t), t += d;
  }
  if (int(s.size()) != frames)
    bad("frame_times: " + std::to_string(s.size()) + " times for " + std::to_string(frames) + " frames");
  if (durations && int(durations->size()) != frames)
    bad("frame_durations: " + std::to_string(durations->size()) + " durations for " + std::to_string(frames) + " frames");
  std::vector<FrameTiming> out(static_cast<std::size_t>(frames));
  for (std::size_t f = 0; f < out.size(); ++f)
    if (!std::isfinite(s[f]) || (f > 0 && s[f] < s[f - 1]))
      bad("frame_times: time " + std::to_string(f) + " is not finite or comes before the one before it");
  for (std::size_t f = 0; f < out.size(); ++f) {
    out[f].start_s = s[f];
    if (durations) out[f].duration_s = (*durations)[f];
    else out[f].duration_s = f + 1 < out.size() ? s[f + 1] - s[f] : f > 0 ? out[f - 1].duration_s : 1.0;
    if (!(std::isfinite(out[f].duration_s) && out[f].duration_s > 0.0))
      bad("frame_durations: frame " + std::to_string(f) + " has no positive finite duration (give frame_durations)");
  }
  return out;
}

template <class T>
void fillFrame(const PinnedArray& a, int t, T* out) {
  const bool direct = a.itemsize == sizeof(T) && a.strides[0] == std::ptrdiff_t(sizeof(T)) &&
                      ((std::is_floating_point_v<T> && a.kind == 'f') || (!std::is_floating_point_v<T> && a.kind == 'u'));
  std::size_t n = 0;
  for (int k = 0; k < a.dims.z; ++k)
    for (int j = 0; j < a.dims.y; ++j) {
      if (direct) {  // a row of the array is a row of the frame
        std::memcpy(out + n, a.base + a.strides[1] * j + a.strides[2] * k + a.strides[3] * t, sizeof(T) * std::size_t(a.dims.x));
        n += std::size_t(a.dims.x);
        continue;
      }
      for (int i = 0; i < a.dims.x; ++i) out[n++] = T(a.at(i, j, k, t));
    }
}

void readFrame(const PinnedArray& a, int t, Volume& out) {
  switch (out.type()) {
    case VoxelType::UInt8: fillFrame(a, t, out.data<std::uint8_t>()); break;
    case VoxelType::UInt16: fillFrame(a, t, out.data<std::uint16_t>()); break;
    case VoxelType::Float32: fillFrame(a, t, out.data<float>()); break;
  }
}

}  // namespace

Sequence sequenceFromArray(const std::string& name, const py::array& data, const py::array& affine,
                           const std::optional<std::vector<double>>& frameTimes,
                           const std::optional<std::vector<double>>& frameDurations) {
  const std::shared_ptr<const PinnedArray> a = pin(data);
  const int frames = data.ndim() == 4 ? int(data.shape(3)) : 1;
  const glm::dmat4 worldFromIndex = lpsFromRasAffine(affine);
  std::vector<FrameTiming> timing = timingOf(frames, frameTimes, frameDurations);
  bool integral = false;
  ValueRange range;
  {
    py::gil_scoped_release release;  // the array stays pinned by `a`
    range = scan(*a, frames, integral);
  }
  const VoxelType type = (a->kind == 'b' || (a->kind == 'u' && a->itemsize == 1)) ? VoxelType::UInt8
                         : integral && range.lo >= 0.0 && range.hi <= 65535.0 ? VoxelType::UInt16
                                                                               : VoxelType::Float32;
  const GridLayout layout{a->dims, type, worldFromIndex};
  Sequence s(name, layout, std::move(timing), [a, layout](int t) {
    Volume v(layout.dims, layout.type, layout.worldFromIndex);
    readFrame(*a, t, v);
    return v;
  });
  s.setIntoReader([a, layout](int t, Volume& v) {
    if (v.dims() != layout.dims || v.type() != layout.type) v = Volume(layout.dims, layout.type, layout.worldFromIndex);
    v.setWorldFromIndex(layout.worldFromIndex);
    readFrame(*a, t, v);
  });
  s.setValueRange(range);
  return s;
}

}  // namespace tvcast::python
