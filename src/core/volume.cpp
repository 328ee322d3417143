#include "core/volume.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <stdexcept>

namespace tvcast {

std::string toString(VoxelType t) {
  switch (t) {
    case VoxelType::UInt8: return "uint8";
    case VoxelType::UInt16: return "uint16";
    case VoxelType::Float32: return "float32";
  }
  return "?";
}

Volume::Volume(Dims dims, VoxelType type, const glm::dmat4& worldFromIndex)
    : dims_(dims), type_(type), worldFromIndex_(worldFromIndex) {
  if (dims.x < 1 || dims.y < 1 || dims.z < 1) throw std::invalid_argument("volume dims must be >= 1");
  const std::size_t n = dims.count();
  switch (type) {
    case VoxelType::UInt8: storage_ = Voxels<std::uint8_t>(n, 0); break;
    case VoxelType::UInt16: storage_ = Voxels<std::uint16_t>(n, 0); break;
    case VoxelType::Float32: storage_ = Voxels<float>(n, 0.0f); break;
  }
}

Volume Volume::onHugePages(Dims dims, VoxelType type, const glm::dmat4& worldFromIndex) {
  if (dims.x < 1 || dims.y < 1 || dims.z < 1) throw std::invalid_argument("volume dims must be >= 1");
  Volume v(Dims{1, 1, 1}, type, worldFromIndex);
  v.dims_ = dims;
  std::visit(
      [&](auto& s) {
        using T = typename std::decay_t<decltype(s)>::value_type;
        s = {};
        reserveOnHugePages(s, dims.count());
        s.assign(dims.count(), T(0));
      },
      v.storage_);
  return v;
}

double Volume::get(std::size_t linear) const {
  return std::visit([linear](const auto& v) { return double(v[linear]); }, storage_);
}

void Volume::set(std::size_t linear, double value) {
  std::visit(
      [linear, value](auto& v) {
        using T = typename std::decay_t<decltype(v)>::value_type;
        if constexpr (std::is_integral_v<T>) {
          const double c = std::clamp(std::round(value), 0.0, double(std::numeric_limits<T>::max()));
          v[linear] = T(c);
        } else {
          v[linear] = T(value);
        }
      },
      storage_);
}

ValueRange Volume::valueRange() const {
  return std::visit(
      [](const auto& v) {
        if (v.empty()) return ValueRange{};
        auto [lo, hi] = std::minmax_element(v.begin(), v.end());
        return ValueRange{double(*lo), double(*hi)};
      },
      storage_);
}

bool Volume::sameGeometry(const Volume& o, double tolerance) const {
  return dims_ == o.dims_ && samePlacement(worldFromIndex_, o.worldFromIndex_, tolerance);
}

bool Volume::samePlacement(const glm::dmat4& a, const glm::dmat4& b, double tolerance) {
  for (int c = 0; c < 4; ++c)
    for (int r = 0; r < 4; ++r)
      if (std::abs(a[c][r] - b[c][r]) > tolerance) return false;
  return true;
}

glm::dmat4 makeWorldFromIndex(const glm::dvec3& spacing, const glm::dvec3& origin, const glm::dmat3& direction) {
  glm::dmat4 m(1.0);
  for (int c = 0; c < 3; ++c) {
    glm::dvec3 axis = direction[c] * spacing[c];
    m[c] = glm::dvec4(axis, 0.0);
  }
  m[3] = glm::dvec4(origin, 1.0);
  return m;
}

std::string geometryProblem(const glm::dmat4& m) {
  for (int c = 0; c < 4; ++c)
    for (int r = 0; r < 4; ++r)
      if (!std::isfinite(m[c][r])) return "its entries are not all finite";
  if (m[0][3] != 0 || m[1][3] != 0 || m[2][3] != 0 || m[3][3] != 1) return "its last row is not [0, 0, 0, 1]";
  double product = 1.0;
  for (int a = 0; a < 3; ++a) {
    const double len = glm::length(glm::dvec3(m[a]));
    if (!(len >= kMinVoxel_mm && len <= kMaxVoxel_mm)) {
      char b[160];
      std::snprintf(b, sizeof b, "it makes a voxel %g mm long along index axis %d (tvcast takes 1e-4 to 1e4 mm)", len, a);
      return b;
    }
    product *= len;
  }
  if (!(std::abs(glm::determinant(glm::dmat3(m))) >= 1e-3 * product)) return "its voxel axes are (nearly) parallel";
  if (!(glm::length(glm::dvec3(m[3])) <= kMaxOrigin_mm)) return "it places the grid more than 1e6 mm (1 km) from the origin";
  return "";
}

}  // namespace tvcast
