#pragma once
#include <cstdint>
#include <span>
#include <stdexcept>
#include <string>
#include <vector>

#include "trl/trl.h"

namespace tvcast {

// A byte image of a Trl (its layout, statistics, boxes and arrays; cursors at frame 0), as the
// out-of-core store keeps each block. The format is versioned by BlockStore::kEncoderVersion.
class TrlCodec {
 public:
  // The Trl must have its cursors at frame 0.
  static std::vector<std::uint8_t> serialize(const Trl& trl);
  // Throws std::runtime_error when the bytes are not a whole serialized Trl.
  static Trl deserialize(std::span<const std::uint8_t> bytes);
};

// FNV-1a, 64 bits, over bytes (the store's checksums).
std::uint64_t fnv1a64(std::span<const std::uint8_t> bytes, std::uint64_t seed = 0xcbf29ce484222325ull);

}  // namespace tvcast
