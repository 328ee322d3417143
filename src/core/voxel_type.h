#pragma once
#include <cstddef>
#include <cstdint>
#include <string>

namespace tvcast {

// Stored voxel types of the core. Loaders map file types onto these (see modalities/).
enum class VoxelType { UInt8, UInt16, Float32 };

constexpr std::size_t bytesPerVoxel(VoxelType t) {
  return t == VoxelType::UInt8 ? 1 : t == VoxelType::UInt16 ? 2 : 4;
}
std::string toString(VoxelType t);

}  // namespace tvcast
