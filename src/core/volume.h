#pragma once
#include <glm/glm.hpp>

#include <cstdint>
#include <string>
#include <variant>
#include <vector>

#include "core/dims.h"
#include "core/large_allocator.h"
#include "core/voxel_type.h"

namespace tvcast {

struct ValueRange {
  double lo = 0.0, hi = 0.0;  // inclusive
  bool contains(double v) const { return v >= lo && v <= hi; }
  bool operator==(const ValueRange&) const = default;
};

// A dense 3D grid of uint8, uint16 or float voxels with its geometry.
// Continuous index space has voxel centres at integer coordinates (as ITK); the grid covers
// [-0.5, n-0.5] on each axis. worldFromIndex maps index space to world millimetres.
class Volume {
 public:
  // The voxels, x fastest (a large frame on huge pages, core/large_allocator.h).
  template <class T>
  using Voxels = std::vector<T, LargeAllocator<T>>;
  using Storage = std::variant<Voxels<std::uint8_t>, Voxels<std::uint16_t>, Voxels<float>>;

  Volume() = default;
  Volume(Dims dims, VoxelType type, const glm::dmat4& worldFromIndex = glm::dmat4(1.0));
  // The same with its voxels on huge pages from a quarter of one on, whatever rounding up to them
  // costs (reserveOnHugePages): for the few whole frames a process keeps and rewrites, as a
  // reader's (4 KiB pages cost the VM about 5 us each to touch first; docs/trl.md).
  static Volume onHugePages(Dims dims, VoxelType type, const glm::dmat4& worldFromIndex = glm::dmat4(1.0));

  const Dims& dims() const { return dims_; }
  VoxelType type() const { return type_; }
  const glm::dmat4& worldFromIndex() const { return worldFromIndex_; }
  glm::dmat4 indexFromWorld() const { return glm::inverse(worldFromIndex_); }
  void setWorldFromIndex(const glm::dmat4& m) { worldFromIndex_ = m; }

  double get(std::size_t linear) const;
  double get(int i, int j, int k) const { return get(dims_.linear(i, j, k)); }
  // Stores v converted to the voxel type: rounded and clamped for integer types.
  void set(std::size_t linear, double v);
  void set(int i, int j, int k, double v) { set(dims_.linear(i, j, k), v); }

  template <class T> const T* data() const { return std::get<Voxels<T>>(storage_).data(); }
  template <class T> T* data() { return std::get<Voxels<T>>(storage_).data(); }
  const Storage& storage() const { return storage_; }

  // Minimum and maximum voxel value.
  ValueRange valueRange() const;
  std::size_t bytes() const { return dims_.count() * bytesPerVoxel(type_); }

  bool sameGeometry(const Volume& o, double tolerance = 1e-6) const;
  // Whether two worldFromIndex matrices agree within `tolerance` in every entry.
  static bool samePlacement(const glm::dmat4& a, const glm::dmat4& b, double tolerance = 1e-6);

 private:
  Dims dims_;
  VoxelType type_ = VoxelType::UInt8;
  glm::dmat4 worldFromIndex_{1.0};
  Storage storage_;
};

// Affine from spacing (mm), origin (mm, world position of voxel 0,0,0) and direction cosines
// (columns are the index axes in world space), as ITK composes them.
glm::dmat4 makeWorldFromIndex(const glm::dvec3& spacing, const glm::dvec3& origin,
                              const glm::dmat3& direction = glm::dmat3(1.0));

// Why a grid's worldFromIndex cannot place voxels in a body (empty when it can): entries not
// finite, a last row other than [0, 0, 0, 1], a voxel axis shorter than 1e-4 mm or longer than
// 1e4 mm, axes nearly parallel (volume under 1e-3 of the axes' lengths' product), or an origin
// beyond 1e6 mm. Loaders and registrations refuse such a geometry naming their source.
std::string geometryProblem(const glm::dmat4& worldFromIndex);
inline constexpr double kMinVoxel_mm = 1e-4, kMaxVoxel_mm = 1e4, kMaxOrigin_mm = 1e6;

}  // namespace tvcast
