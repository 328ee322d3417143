// The block store's readers: the manifest (JSON, then every entry checked), a block's TRL byte
// image, a frame block's base and one of its slices. The first byte chooses the reader. Inside
// the store these decoders' std::runtime_error / std::invalid_argument are wrapped with the store,
// the block and the file (BlockStore::read); any other exception or a crash is a finding.
#include <algorithm>
#include <cstring>
#include <span>
#include <stdexcept>
#include <string_view>

#include "core/json_object.h"
#include "fuzz_target.h"
#include "ooc/frame_block.h"
#include "ooc/store_manifest.h"
#include "trl/trl_codec.h"

namespace {

template <class F>
void decode(F&& f) {
  try {
    f();
  } catch (const std::runtime_error&) {
  } catch (const std::invalid_argument&) {
  }
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using namespace tvcast;
  if (size < 1) return 0;
  const std::span<const std::uint8_t> rest(data + 1, size - 1);
  switch (data[0] % 3) {
    case 0:
      fuzz::expectNamedErrors("manifest.json", [&] {
        const nlohmann::json j = parseJsonText(std::string_view(reinterpret_cast<const char*>(rest.data()), rest.size()), "manifest.json");
        if (isStoreManifest(j)) (void)parseManifest(j, "manifest.json");
      });
      break;
    case 1:
      decode([&] { (void)TrlCodec::deserialize(rest); });
      break;
    default: {
      // [nx, ny, nz, type, frames, region, base length (uint32)], the base, then a slice.
      if (rest.size() < 10) return 0;
      const Dims d{1 + rest[0] % 8, 1 + rest[1] % 8, 1 + rest[2] % 8};
      const VoxelType type = VoxelType(rest[3] % 3);
      const int frames = 1 + rest[4] % 8;
      const bool region = rest[5] & 1;
      std::uint32_t baseBytes = 0;
      std::memcpy(&baseBytes, rest.data() + 6, 4);
      const std::span<const std::uint8_t> payload = rest.subspan(10);
      baseBytes = std::min<std::uint32_t>(baseBytes, std::uint32_t(payload.size()));
      decode([&] {
        auto fb = FrameBlock::fromBase(payload.first(baseBytes), d, type, frames, region);
        const std::span<const std::uint8_t> slice = payload.subspan(baseBytes);
        fb->applySlice(slice.empty() ? 0 : slice[0] % frames, slice);
      });
    }
  }
  return 0;
}
