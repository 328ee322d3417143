// Seeds for fuzz_store, made from a small phantom: a manifest, a TRL byte image, a frame block's
// base with a slice (written by `fuzz_replay_store --write-seeds DIR`).
#include <cstring>
#include <fstream>

#include "fuzz_target.h"
#include "ooc/block_store.h"
#include "ooc/store_manifest.h"
#include "phantoms.h"
#include "trl/cell_activity.h"
#include "trl/trl_codec.h"

namespace tvcast::fuzz {

void writeSeeds(const std::filesystem::path& dir) {
  namespace fs = std::filesystem;
  fs::create_directories(dir);
  const Sequence seq = makeMovingball(8, 3);
  TransferFunction tf;
  tf.emptyThreshold = 1;
  auto put = [&](const std::string& name, std::uint8_t target, const std::vector<std::uint8_t>& bytes) {
    std::ofstream out(dir / name, std::ios::binary);
    out.put(char(target));
    out.write(reinterpret_cast<const char*>(bytes.data()), std::streamsize(bytes.size()));
  };
  // A manifest of a store of the phantom.
  const fs::path store = fs::temp_directory_path() / ("tvcast-seed-store-" + std::to_string(::getpid()));
  StoreOptions o;
  o.blockBytes = 2000;
  BlockStore::build(store, {StoreInput{seq, tf}}, o, "seed");
  std::ifstream in(store / "manifest.json");
  const std::string manifest((std::istreambuf_iterator<char>(in)), {});
  put("manifest", 0, std::vector<std::uint8_t>(manifest.begin(), manifest.end()));
  fs::remove_all(store);
  // The phantom's TRL, and its base and first slice as one block.
  Trl trl = Trl::build(seq, tf);
  put("trl", 1, TrlCodec::serialize(trl));
  CellActivity a = CellActivity::build(trl, Classifier::forVoxels(tf, 1.0, trl.type(), seq.valueRange()));
  trl.seek(0);
  a.seek(0);
  const std::vector<std::uint8_t> base = FrameBlock::basePayload(trl, a, {}, {});
  const std::vector<std::uint8_t> slice = FrameBlock::slicePayload(trl, a);
  // Header (10 bytes: dims - 1, voxel type, frames - 1, pad, the base's byte count), base, slice;
  // sized once (g++ 12 warns falsely of an overread on inserts into a small vector).
  std::vector<std::uint8_t> block(10 + base.size() + slice.size(), 0);
  const std::uint8_t head[6] = {std::uint8_t(seq.dims().x - 1), std::uint8_t(seq.dims().y - 1),
                                std::uint8_t(seq.dims().z - 1), std::uint8_t(trl.type()),
                                std::uint8_t(trl.frames() - 1), 0};
  std::memcpy(block.data(), head, sizeof head);
  const std::uint32_t n = std::uint32_t(base.size());
  std::memcpy(block.data() + 6, &n, 4);
  if (!base.empty()) std::memcpy(block.data() + 10, base.data(), base.size());
  if (!slice.empty()) std::memcpy(block.data() + 10 + base.size(), slice.data(), slice.size());
  put("frame_block", 2, block);
}

}  // namespace tvcast::fuzz
