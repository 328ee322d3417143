#pragma once
#include <glm/glm.hpp>

#include <cstdint>
#include <filesystem>
#include <functional>
#include <memory>
#include <optional>
#include <stdexcept>
#include <string>
#include <vector>

#include "classify/transfer_function.h"
#include "core/sequence.h"
#include "core/uninitialized_allocator.h"
#include "ooc/bon_octree.h"
#include "ooc/frame_block.h"
#include "trl/trl.h"

namespace tvcast {

// A store that cannot be read: names the store and the block or manifest entry.
struct BlockStoreError : std::runtime_error {
  using std::runtime_error::runtime_error;
};

// One file of the store (relative to the store), checked when read.
struct StoredFile {
  std::string file;
  std::uint64_t bytes = 0;     // file size
  std::uint64_t rawBytes = 0;  // payload after decompression
  std::uint64_t checksum = 0;  // FNV-1a 64 of the file
};

// One stored block: the TRL of a span over the cells lo..hi-1 of its modality's grid (index
// space of the full grid); its voxels are max(lo - halo, 0)..min(hi + halo, n-1) (halo: its
// modality's), so the +1 voxels trilinear interpolation needs across the block's high faces are
// inside it, and with a halo of 1 the voxels the gradients of a shaded sample read too. The
// StoredFile is the span's block file (`<octree path>.blk`).
struct BlockInfo : StoredFile {
  std::string path;          // octree path
  glm::ivec3 lo{0}, hi{0};   // cells, full grid
  std::uint64_t trlBytes = 0;  // the block's TRL in memory
  std::optional<Box> nonEmpty;  // voxels non-empty at some frame of the span, full grid index space
  // Frame-to-frame files (FrameBlock) of a non-empty block of a time-varying modality: its base
  // and one slice per span frame; none otherwise.
  std::optional<StoredFile> base;
  std::vector<StoredFile> slices;
  // A cell of the block changes relevantly (for the activity's classifier) at the span's first
  // frame from the previous span's last frame, judged on the raw frames (its base has the cells;
  // an empty block only this flag).
  bool changedAtStart = false;
  // The block's voxels: their count per axis and the first one's index in the full grid.
  Dims voxelDims(const Dims& grid, int halo) const { return voxelDimsOf(lo, hi, grid, halo); }
  glm::ivec3 origin(int halo) const { return originOf(lo, halo); }
  static Dims voxelDimsOf(const glm::ivec3& lo, const glm::ivec3& hi, const Dims& grid, int halo);
  static glm::ivec3 originOf(const glm::ivec3& lo, int halo) { return glm::max(lo - halo, glm::ivec3(0)); }
};

struct SpanInfo {
  int first = 0, frames = 1;  // frames first .. first+frames-1 of the study
  std::vector<BlockInfo> blocks;  // octree path order
  std::optional<Box> nonEmpty;    // union of the blocks'
};

struct StoredModality {
  std::string name;
  GridLayout layout;
  int frames = 1;
  ValueRange valueRange;
  int grain = 1;  // octree grain, cells
  bool region = false;  // blocks carry their cells of a region
  // Voxels a block holds beyond its cells' on every side (within the grid): 1 for a time-varying
  // modality whose transfer function reads gradients (a shaded sample reads the 4 x 4 x 4 voxels
  // around its cell, docs/exactness.md §7), else 0. Its blocks' cell activity takes the changes of
  // those voxels (stencil 1).
  int halo = 0;
  Dims blockVoxels(const BlockInfo& b) const { return b.voxelDims(layout.dims, halo); }
  // The empty threshold and selection of the cell activity in the blocks' slices (FrameBlock):
  // exact for a transfer function with both the same.
  double activityThreshold = 0.0;
  std::vector<ValueRange> activitySelection;
  bool hasSlices() const { return frames > 1; }
  std::vector<SpanInfo> spans;
  int spanOf(int frame) const;  // the span holding a study frame (a static modality: 0)
};

// What the store encodes for one modality: its raw frames (read one at a time), the transfer
// function whose empty threshold the TRL uses, the lossy TRL's tolerance and the cells of the
// full grid in the study's region (SampleRegion::cells; nullptr: no region). The TRL codes the
// voxels of the cells not outside it, as in core.
struct StoreInput {
  Sequence raw;
  TransferFunction coding;
  double tolerance = 0.0;
  std::shared_ptr<const CellGrid> region;
};

struct StoreOptions {
  int spanFrames = 0;                     // frames per time span; 0: one span
  std::size_t blockBytes = 64u << 20;     // a node is split while its TRL and cell activity exceed this
  std::size_t buildBytes = 512u << 20;    // memory for the block encoders of one pass over a span
};

// A block read back: its TRL (cursors at the span's first frame) and its cells of the region.
struct LoadedBlock {
  Trl trl;
  std::vector<std::uint8_t> regionCells;  // per block cell: kCellOutside / Inside / Partial; empty: no region
};

// The out-of-core store of a study (the paper's section 6; the files: docs/out-of-core.md): per modality, time spans, each
// split in space by a branch-on-need octree into blocks whose encoded size fits the block budget;
// only the leaves are stored, one zstd-compressed file per block named by its octree path, listed
// with bounds, sizes and checksums in manifest.json. Beside it, a non-empty block of a
// time-varying modality has a base and one slice per span frame (FrameBlock), zstd-compressed
// files named by the octree path (and the frame), which the renderers read instead: at each frame
// only that frame's slice.
class BlockStore {
 public:
  static constexpr int kEncoderVersion = 8;  // 8: halos; changes at a span's start from the raw frames

  // Streams every modality's frames into a new store at `dir` (a span is read once per pass of
  // block encoders that fit buildBytes). The store is built beside `dir` and renamed into place
  // when complete, so an interrupted build leaves no store. `fingerprint` names the inputs.
  static BlockStore build(const std::filesystem::path& dir, const std::vector<StoreInput>& inputs,
                          const StoreOptions& options, const std::string& fingerprint);

  // build() in its three steps, for a store that several processes build together (tvcast-mpi:
  // each encodes its own spans into one build folder on a shared filesystem). Each span is encoded
  // alone (its start judged against the raw frame before it), so the parts are independent.
  // begin: the build folder beside `dir`, leftovers of dead builds removed (one process).
  static std::filesystem::path beginBuild(const std::filesystem::path& dir);
  // Encodes into the build folder `tmp` the spans whose first frame `mine` takes (a static
  // modality's one span has first frame 0); returns every modality with those spans only.
  static std::vector<StoredModality> encodeSpans(const std::filesystem::path& tmp, const std::vector<StoreInput>& inputs,
                                                 const StoreOptions& options, const std::function<bool(int)>& mine);
  // Merges the parts' spans (every span of every modality in exactly one part, else
  // BlockStoreError naming it), writes the manifest and renames `tmp` into `dir` (one process).
  static BlockStore commitBuild(const std::filesystem::path& dir, const std::filesystem::path& tmp,
                                const std::vector<std::vector<StoredModality>>& parts, const StoreOptions& options,
                                const std::string& fingerprint, double buildSeconds);
  // Removes a build folder that will not be committed.
  static void abandonBuild(const std::filesystem::path& tmp);
  // The store at `dir` when it is complete and was built from `fingerprint` by this encoder
  // (kEncoderVersion and this tvcast version); otherwise nullopt with the reason.
  static std::optional<BlockStore> open(const std::filesystem::path& dir, const std::string& fingerprint,
                                        std::string* whyNot = nullptr);

  const std::filesystem::path& dir() const { return dir_; }
  const std::vector<StoredModality>& modalities() const { return modalities_; }
  const StoreOptions& options() const { return options_; }
  double buildSeconds() const { return buildSeconds_; }
  std::uint64_t fileBytes() const;
  std::size_t blockCount() const;

  // Reads, checks (size, checksum) and decodes one block; BlockStoreError naming it otherwise.
  LoadedBlock read(int modality, int span, int block) const;
  // A block's frame-to-frame base, at no frame yet, and its slice of span frame t; checked and
  // decoded, BlockStoreError naming the file otherwise. Only for blocks with `base`.
  std::shared_ptr<FrameBlock> readBase(int modality, int span, int block) const;
  void readSlice(int modality, int span, int block, int t, FrameBlock& into) const;

 private:
  // A file of `block` read and checked (size, checksum, the identity in its header), decompressed;
  // `what` names it in errors.
  UninitializedVector<std::uint8_t> readPayload(const StoredFile& f, const BlockInfo& block,
                                                const std::string& what) const;
  std::string describe(int modality, int span, int block, const std::string& file) const;

  std::filesystem::path dir_;
  std::vector<StoredModality> modalities_;
  StoreOptions options_;
  double buildSeconds_ = 0.0;
};

}  // namespace tvcast
