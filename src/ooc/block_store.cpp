#include "ooc/block_store.h"

#include <fcntl.h>
#include <signal.h>
#include <sys/stat.h>
#include <unistd.h>
#include <zstd.h>

#include <algorithm>
#include <cerrno>
#include <chrono>
#include <cmath>
#include <cstring>
#include <fstream>
#include <memory>
#include <nlohmann/json.hpp>
#include <sstream>

#include "core/memory.h"
#include "core/seconds_since.h"
#include "ooc/store_manifest.h"
#include "trl/cell_grid.h"
#include "trl/trl_codec.h"
#include "trl/trl_encoder.h"

namespace tvcast {

namespace fs = std::filesystem;
using nlohmann::json;

Dims BlockInfo::voxelDimsOf(const glm::ivec3& lo, const glm::ivec3& hi, const Dims& grid, int halo) {
  auto axis = [&](int lo, int hi, int n) { return std::min(hi + halo, n - 1) - std::max(lo - halo, 0) + 1; };
  return {axis(lo.x, hi.x, grid.x), axis(lo.y, hi.y, grid.y), axis(lo.z, hi.z, grid.z)};
}

int StoredModality::spanOf(int frame) const {
  if (frames == 1) return 0;
  for (std::size_t s = 0; s < spans.size(); ++s)
    if (frame >= spans[s].first && frame < spans[s].first + spans[s].frames) return int(s);
  throw std::out_of_range("frame " + std::to_string(frame) + " is in no span of '" + name + "'");
}

namespace {

std::optional<Box> unite(const std::optional<Box>& a, const std::optional<Box>& b) {
  if (!a) return b;
  if (!b) return a;
  return Box{glm::min(a->lo, b->lo), glm::max(a->hi, b->hi)};
}

glm::ivec3 cellCount(const Dims& d) {
  const Dims c = CellGrid::cellDims(d);
  return {c.x, c.y, c.z};
}

// Per brick of grain^3 cells: voxels, changes and changing voxels of one span, as summed-area
// tables, for the octree's size estimate.
struct SpanEstimate {
  glm::ivec3 bricks{0};
  std::vector<double> changes, changing, nonEmpty;  // (bx+1)(by+1)(bz+1) prefix sums
  std::size_t at(int i, int j, int k) const {
    return (std::size_t(k) * std::size_t(bricks.y + 1) + std::size_t(j)) * std::size_t(bricks.x + 1) + std::size_t(i);
  }
  double sum(const std::vector<double>& s, glm::ivec3 lo, glm::ivec3 hi) const {
    return s[at(hi.x, hi.y, hi.z)] - s[at(lo.x, hi.y, hi.z)] - s[at(hi.x, lo.y, hi.z)] - s[at(hi.x, hi.y, lo.z)] +
           s[at(lo.x, lo.y, hi.z)] + s[at(lo.x, hi.y, lo.z)] + s[at(hi.x, lo.y, lo.z)] - s[at(lo.x, lo.y, lo.z)];
  }
};

template <class T>
void markNonEmpty(const T* x, std::size_t n, double thr, std::vector<std::uint64_t>& bits) {
  for (std::size_t v = 0; v < n; ++v)
    if (!(double(x[v]) < thr)) bits[v >> 6] |= std::uint64_t(1) << (v & 63);
}

template <class T>
void countChanges(const T* prev, const T* x, const Dims& d, double thr, int grain, const glm::ivec3& bricks,
                  std::vector<double>& changes, std::vector<std::uint64_t>& changedBits) {
  std::size_t v = 0;
  for (int k = 0; k < d.z; ++k)
    for (int j = 0; j < d.y; ++j)
      for (int i = 0; i < d.x; ++i, ++v) {
        if (x[v] == prev[v]) continue;
        if (double(x[v]) < thr && double(prev[v]) < thr) continue;
        const int bi = std::min(i / grain, bricks.x - 1), bj = std::min(j / grain, bricks.y - 1),
                  bk = std::min(k / grain, bricks.z - 1);
        changes[(std::size_t(bk) * std::size_t(bricks.y) + std::size_t(bj)) * std::size_t(bricks.x) + std::size_t(bi)] += 1;
        changedBits[v >> 6] |= std::uint64_t(1) << (v & 63);
      }
}

void prefixSums(std::vector<double>& raw, const glm::ivec3& b, std::vector<double>& out, const SpanEstimate& e) {
  out.assign(std::size_t(b.x + 1) * std::size_t(b.y + 1) * std::size_t(b.z + 1), 0.0);
  for (int k = 0; k < b.z; ++k)
    for (int j = 0; j < b.y; ++j)
      for (int i = 0; i < b.x; ++i) {
        const double v = raw[(std::size_t(k) * std::size_t(b.y) + std::size_t(j)) * std::size_t(b.x) + std::size_t(i)];
        out[e.at(i + 1, j + 1, k + 1)] = v + out[e.at(i, j + 1, k + 1)] + out[e.at(i + 1, j, k + 1)] +
                                         out[e.at(i + 1, j + 1, k)] - out[e.at(i, j, k + 1)] - out[e.at(i, j + 1, k)] -
                                         out[e.at(i + 1, j, k)] + out[e.at(i, j, k)];
      }
}

// One pass over a span's frames: where its changes are.
SpanEstimate estimateSpan(const StoreInput& in, int first, int frames, int grain) {
  const Dims d = in.raw.dims();
  const glm::ivec3 cells = cellCount(d);
  SpanEstimate e;
  e.bricks = (cells + grain - 1) / grain;
  const std::size_t nb = std::size_t(e.bricks.x) * std::size_t(e.bricks.y) * std::size_t(e.bricks.z);
  std::vector<double> changes(nb, 0.0), changing(nb, 0.0), nonEmpty(nb, 0.0);
  std::vector<std::uint64_t> changedBits((d.count() + 63) / 64, 0), nonEmptyBits((d.count() + 63) / 64, 0);
  Volume prev;
  for (int t = 0; t < frames; ++t) {
    Volume f = in.raw.frame(first + t);
    std::visit([&](const auto& s) { markNonEmpty(s.data(), d.count(), in.coding.emptyThreshold, nonEmptyBits); },
               f.storage());
    if (t > 0) {
      std::visit(
          [&](const auto& s) {
            using T = typename std::decay_t<decltype(s)>::value_type;
            countChanges(prev.data<T>(), s.data(), d, in.coding.emptyThreshold, grain, e.bricks, changes, changedBits);
          },
          f.storage());
    }
    prev = std::move(f);
  }
  std::size_t v = 0;
  for (int k = 0; k < d.z; ++k)
    for (int j = 0; j < d.y; ++j)
      for (int i = 0; i < d.x; ++i, ++v)
        if ((changedBits[v >> 6] | nonEmptyBits[v >> 6]) >> (v & 63) & 1u) {
          const int bi = std::min(i / grain, e.bricks.x - 1), bj = std::min(j / grain, e.bricks.y - 1),
                    bk = std::min(k / grain, e.bricks.z - 1);
          const std::size_t b =
              (std::size_t(bk) * std::size_t(e.bricks.y) + std::size_t(bj)) * std::size_t(e.bricks.x) + std::size_t(bi);
          if ((changedBits[v >> 6] >> (v & 63)) & 1u) changing[b] += 1;
          if ((nonEmptyBits[v >> 6] >> (v & 63)) & 1u) nonEmpty[b] += 1;
        }
  prefixSums(changes, e.bricks, e.changes, e);
  prefixSums(changing, e.bricks, e.changing, e);
  prefixSums(nonEmpty, e.bricks, e.nonEmpty, e);
  return e;
}

// Bytes of a block in memory: its TRL (values, bits, cursors, codes) and the cell activity built
// from it at load (a state per cell, bit sets, relevant change frames).
double residentEstimate(const StoredModality& m, const SpanEstimate& e, const glm::ivec3& lo, const glm::ivec3& hi) {
  const Dims vd = BlockInfo::voxelDimsOf(lo, hi, m.layout.dims, m.halo);
  const double voxels = double(vd.count());
  const double bpv = double(bytesPerVoxel(m.layout.type));
  const glm::ivec3 blo = lo / m.grain, bhi = glm::min((hi + m.grain - 1) / m.grain, e.bricks);
  const double changes = e.sum(e.changes, blo, bhi), changing = e.sum(e.changing, blo, bhi);
  return voxels * (bpv + 4.5) + changing * (bpv + 2.0) + changes * (bpv + 1.0 + 2.0 * 8.0 / 8.0) + 256.0;
}

// Empty space is split off: a node of at least kEmptySplitCells cells of which fewer than an
// eighth hold a voxel non-empty at some frame of the span, but not none, is split, so that the
// blocks read (and their cell activity) cover little empty space; empty blocks are never read.
constexpr double kEmptySplitCells = 32.0 * 32.0 * 32.0;
bool separatesEmptySpace(const StoredModality& m, const SpanEstimate& e, const glm::ivec3& lo, const glm::ivec3& hi) {
  const glm::dvec3 ext = glm::dvec3(hi - lo);
  const double cells = ext.x * ext.y * ext.z;
  if (cells < kEmptySplitCells) return false;
  const glm::ivec3 blo = lo / m.grain, bhi = glm::min((hi + m.grain - 1) / m.grain, e.bricks);
  const double nonEmpty = e.sum(e.nonEmpty, blo, bhi);
  return nonEmpty > 0 && nonEmpty < cells / 8.0;
}

// Memory of a block's encoder over a span.
double encoderEstimate(const StoredModality& m, const SpanEstimate& e, const OctreeLeaf& leaf) {
  const Dims vd = BlockInfo::voxelDimsOf(leaf.lo, leaf.hi, m.layout.dims, m.halo);
  const double bpv = double(bytesPerVoxel(m.layout.type));
  const glm::ivec3 blo = leaf.lo / m.grain, bhi = glm::min((leaf.hi + m.grain - 1) / m.grain, e.bricks);
  return double(vd.count()) * (3.0 * bpv + 2.0) + e.sum(e.changes, blo, bhi) * 12.0 + 1024.0;
}

// Copies the block's voxels out of a full frame (x fastest).
void crop(const void* full, std::size_t bpv, const Dims& d, const glm::ivec3& lo, const Dims& bd,
          std::vector<std::uint8_t>& out) {
  out.resize(bd.count() * bpv);
  const auto* src = static_cast<const std::uint8_t*>(full);
  std::size_t o = 0;
  for (int k = 0; k < bd.z; ++k)
    for (int j = 0; j < bd.y; ++j) {
      const std::size_t s = d.linear(lo.x, lo.y + j, lo.z + k) * bpv;
      std::memcpy(out.data() + o, src + s, std::size_t(bd.x) * bpv);
      o += std::size_t(bd.x) * bpv;
    }
}

// A store file: this magic, the file's identity (uint16 length, then storeFileIdentity), the
// payload's size (uint64) and the zstd-compressed payload.
constexpr char kBlockMagic[8] = {'T', 'V', 'C', 'B', 'L', 'K', '0', '2'};

std::vector<std::uint8_t> blockPayload(const Trl& trl, const std::vector<std::uint8_t>& regionCells) {
  std::vector<std::uint8_t> p = TrlCodec::serialize(trl);
  const std::uint64_t n = regionCells.size();
  const auto* np = reinterpret_cast<const std::uint8_t*>(&n);
  p.insert(p.end(), np, np + sizeof n);
  p.insert(p.end(), regionCells.begin(), regionCells.end());
  return p;
}

std::vector<std::uint8_t> compressBlock(const std::vector<std::uint8_t>& payload, const std::string& identity) {
  const std::size_t head = sizeof kBlockMagic + 2 + identity.size() + 8;
  std::vector<std::uint8_t> out(head + ZSTD_compressBound(payload.size()));
  std::memcpy(out.data(), kBlockMagic, sizeof kBlockMagic);
  const std::uint16_t len = std::uint16_t(identity.size());
  std::memcpy(out.data() + sizeof kBlockMagic, &len, 2);
  std::memcpy(out.data() + sizeof kBlockMagic + 2, identity.data(), identity.size());
  const std::uint64_t raw = payload.size();
  std::memcpy(out.data() + head - 8, &raw, 8);
  const std::size_t n = ZSTD_compress(out.data() + head, out.size() - head, payload.data(), payload.size(), 1);
  if (ZSTD_isError(n)) throw std::runtime_error(std::string("zstd: ") + ZSTD_getErrorName(n));
  out.resize(head + n);
  return out;
}

void writeFile(const fs::path& p, const std::vector<std::uint8_t>& bytes) {
  fs::create_directories(p.parent_path());
  std::ofstream f(p, std::ios::binary | std::ios::trunc);
  f.write(reinterpret_cast<const char*>(bytes.data()), std::streamsize(bytes.size()));
  f.close();
  if (!f) throw BlockStoreError(p.string() + ": cannot write the block");
}

int grainFor(const Dims& d) {
  const glm::ivec3 c = cellCount(d);
  int g = 1;
  while (double((c.x + g - 1) / g) * double((c.y + g - 1) / g) * double((c.z + g - 1) / g) > double(1 << 21)) g *= 2;
  return g;
}

StoredFile writeCompressed(const fs::path& store, const std::string& name, const std::vector<std::uint8_t>& payload,
                           const BlockInfo& bi) {
  const std::vector<std::uint8_t> file = compressBlock(payload, storeFileIdentity(name, bi.lo, bi.hi));
  writeFile(store / name, file);
  return {name, file.size(), payload.size(), fnv1a64(file)};
}

// The block's frame-to-frame base and slices (FrameBlock), from its TRL (cursors at frame 0,
// left at the span's last frame).
void writeFrameFiles(const fs::path& store, const Classifier& coarse, Trl& trl, const CellGrid* region,
                     const std::vector<std::uint64_t>& changedAtStart, int stencil, BlockInfo& bi) {
  CellActivity a = CellActivity::build(trl, coarse, region, 0, 0, stencil);
  const std::string stem = bi.file.substr(0, bi.file.size() - 4);  // without ".blk"
  const std::vector<std::uint8_t> regionCells =
      region ? std::vector<std::uint8_t>(region->flag.begin(), region->flag.end()) : std::vector<std::uint8_t>{};
  bi.base = writeCompressed(store, stem + ".base", FrameBlock::basePayload(trl, a, regionCells, changedAtStart), bi);
  for (int t = 0; t < trl.frames(); ++t) {
    trl.seek(t);
    a.seek(t);
    bi.slices.push_back(writeCompressed(store, stem + sliceSuffix(t), FrameBlock::slicePayload(trl, a), bi));
  }
}

// Why `dir` is not a folder a store build may replace: empty when it is absent, empty, or holds
// only what a build writes (a tvcast manifest and m<N>/s<NNNN>/ folders of store files).
std::string notAStoreFolder(const fs::path& dir) {
  std::error_code ec;
  if (!fs::exists(dir, ec)) return "";
  if (!fs::is_directory(dir, ec)) return "exists and is not a folder";
  if (fs::is_empty(dir, ec)) return "";
  const fs::path mp = dir / "manifest.json";
  if (!fs::is_regular_file(mp, ec)) return "holds no manifest.json: it is not a block store";
  json j;
  try {
    std::ifstream f(mp);
    j = json::parse(f);
  } catch (const std::exception&) {
    return "its manifest.json is not valid JSON: it is not a block store tvcast wrote";
  }
  if (!isStoreManifest(j)) return "its manifest.json is not a tvcast block store's (/format)";
  auto numbered = [](const std::string& n, char c, std::size_t digits) {
    return n.size() > 1 && n[0] == c && (digits == 0 || n.size() == digits + 1) &&
           n.find_first_not_of("0123456789", 1) == std::string::npos;
  };
  auto storeFile = [](const std::string& n) {
    const std::size_t dot = n.rfind('.');
    if (dot == std::string::npos || n.empty() || n[0] != 'r') return false;
    const std::string ext = n.substr(dot);
    return ext == ".blk" || ext == ".base" ||
           (ext.size() == 6 && ext[1] == 'f' && ext.find_first_not_of("0123456789", 2) == std::string::npos);
  };
  for (const auto& e : fs::directory_iterator(dir)) {
    const std::string n = e.path().filename().string();
    if (n == "manifest.json") continue;
    if (e.is_symlink() || !e.is_directory() || !numbered(n, 'm', 0)) return "holds '" + n + "', which a store build does not write";
    for (const auto& s : fs::directory_iterator(e.path())) {
      const std::string sn = s.path().filename().string();
      if (s.is_symlink() || !s.is_directory() || !numbered(sn, 's', 4)) return "holds '" + n + "/" + sn + "', which a store build does not write";
      for (const auto& f : fs::directory_iterator(s.path()))
        if (f.is_symlink() || !f.is_regular_file() || !storeFile(f.path().filename().string()))
          return "holds '" + n + "/" + sn + "/" + f.path().filename().string() + "', which a store build does not write";
    }
  }
  return "";
}

// The folder a store is built in, beside `dir` (renamed into place when complete), after the
// leftovers of interrupted builds (of processes no longer running) are removed. Refuses a `dir`
// that is not a store tvcast wrote: it never deletes what it did not write.
fs::path prepareBuildFolder(const fs::path& dir) {
  if (const std::string why = notAStoreFolder(dir); !why.empty())
    throw BlockStoreError(dir.string() + ": " + why + "; not overwriting it (choose another store folder, or remove it)");
  const fs::path parent = dir.parent_path().empty() ? fs::path(".") : dir.parent_path();
  const std::string prefix = dir.filename().string() + ".partial-";
  if (fs::exists(parent))
    for (const auto& e : fs::directory_iterator(parent)) {
      const std::string n = e.path().filename().string();
      if (n.rfind(prefix, 0) != 0) continue;
      const std::string pid = n.substr(prefix.size());
      if (pid.empty() || pid.find_first_not_of("0123456789") != std::string::npos || pid.size() > 9) continue;
      if (::kill(pid_t(std::stol(pid)), 0) == 0 || errno != ESRCH) continue;  // its build may still be running
      fs::remove_all(e.path());
    }
  const fs::path tmp = dir.string() + ".partial-" + std::to_string(::getpid());
  fs::remove_all(tmp);
  fs::create_directories(tmp);
  return tmp;
}

// Encodes one modality into the store being built at `tmp`: span by span, each split by its BON
// octree into blocks, each block's TRL (and frame files) written as it is finished.
class ModalityEncoder {
 public:
  ModalityEncoder(const fs::path& tmp, std::size_t index, const StoreInput& in, const StoreOptions& options)
      : tmp_(tmp), index_(index), in_(in), options_(options) {
    m_.name = in.raw.name();
    m_.layout = in.raw.layout();
    m_.frames = in.raw.frameCount();
    m_.valueRange = in.raw.type() == VoxelType::UInt8 ? ValueRange{0.0, 255.0} : in.raw.valueRange();
    m_.grain = grainFor(m_.layout.dims);
    m_.region = in.region != nullptr;
    m_.activityThreshold = in.coding.emptyThreshold;
    m_.activitySelection = in.coding.selection;
    if (in.region) {
      if (!(in.region->cells == CellGrid::cellDims(m_.layout.dims)))
        throw std::invalid_argument("modality '" + m_.name + "': the region's cells do not match the grid");
      insideVoxels_ = voxelsOfCells(*in.region, m_.layout.dims);
    }
    span_ = m_.frames == 1 || options.spanFrames == 0 ? m_.frames : std::min(options.spanFrames, m_.frames);
    bpv_ = bytesPerVoxel(m_.layout.type);
    coarse_ = coarseClassifier(in.coding, m_.valueRange, m_.layout.type);
    // With several spans, a span's blocks mark the cells that change relevantly at its first
    // frame, from the raw frame before it (docs/out-of-core.md: each span is encoded on its own).
    acrossSpans_ = m_.hasSlices() && span_ < m_.frames;
    // A time-varying modality read through gradients: its blocks hold the voxels those read.
    m_.halo = m_.hasSlices() && in.coding.usesGradient() ? 1 : 0;
  }

  // The spans whose first frame `mine` takes.
  StoredModality encode(const std::function<bool(int)>& mine) {
    for (int first = 0; first < m_.frames; first += span_)
      if (mine(first)) encodeSpan(first);
    return std::move(m_);
  }

 private:
  // The span's octree, then passes over its frames, each feeding the encoders of leaves that fit
  // buildBytes together.
  void encodeSpan(int first) {
    SpanInfo si;
    si.first = first;
    si.frames = std::min(span_, m_.frames - first);
    const SpanEstimate est = estimateSpan(in_, first, si.frames, m_.grain);
    before_.reset();
    if (acrossSpans_ && first > 0) before_ = in_.raw.frame(first - 1);
    const std::vector<OctreeLeaf> leaves = buildBonOctree(
        cellCount(m_.layout.dims), m_.grain, double(options_.blockBytes),
        [&](const glm::ivec3& lo, const glm::ivec3& hi) { return residentEstimate(m_, est, lo, hi); },
        [&](const glm::ivec3& lo, const glm::ivec3& hi) { return separatesEmptySpace(m_, est, lo, hi); });
    si.blocks.resize(leaves.size());
    std::size_t next = 0;
    while (next < leaves.size()) {
      std::size_t end = next;
      double bytes = 0;
      while (end < leaves.size() &&
             (end == next || bytes + encoderEstimate(m_, est, leaves[end]) <= double(options_.buildBytes)))
        bytes += encoderEstimate(m_, est, leaves[end++]);
      encodePass(si, leaves, next, end);
      next = end;
    }
    m_.spans.push_back(std::move(si));
  }

  // One pass over the span's frames for leaves next..end-1, one frame in memory at a time.
  void encodePass(SpanInfo& si, const std::vector<OctreeLeaf>& leaves, std::size_t next, std::size_t end) {
    std::vector<TrlEncoder> encoders;
    // Per block: its voxels the TRL codes in the region, and its cells of the region.
    std::vector<std::vector<std::uint8_t>> insides(end - next), regionCells(end - next);
    std::vector<std::uint8_t> scratch;
    for (std::size_t b = next; b < end; ++b) {
      const Dims bd = BlockInfo::voxelDimsOf(leaves[b].lo, leaves[b].hi, m_.layout.dims, m_.halo);
      const glm::ivec3 o = BlockInfo::originOf(leaves[b].lo, m_.halo);
      GridLayout bl{bd, m_.layout.type, m_.layout.worldFromIndex};
      if (in_.region) {
        crop(insideVoxels_.data(), 1, m_.layout.dims, o, bd, insides[b - next]);
        crop(in_.region->flag.data(), 1, in_.region->cells, o, CellGrid::cellDims(bd), regionCells[b - next]);
      }
      encoders.emplace_back(m_.name + " block " + leaves[b].path, bl, si.frames, in_.coding, in_.tolerance,
                            in_.region ? insides[b - next].data() : nullptr, 0);
    }
    for (int t = 0; t < si.frames; ++t) {
      const Volume f = in_.raw.frame(si.first + t);
      if (!(f.dims() == m_.layout.dims) || f.type() != m_.layout.type)
        throw std::invalid_argument("modality '" + m_.name + "': frame " + std::to_string(si.first + t) +
                                    " does not match the first frame's grid");
      const void* data = nullptr;
      std::visit([&](const auto& s) { data = s.data(); }, f.storage());
      for (std::size_t b = next; b < end; ++b) {
        const Dims bd = BlockInfo::voxelDimsOf(leaves[b].lo, leaves[b].hi, m_.layout.dims, m_.halo);
        crop(data, bpv_, m_.layout.dims, BlockInfo::originOf(leaves[b].lo, m_.halo), bd, scratch);
        encoders[b - next].add(scratch.data());
      }
    }
    for (std::size_t b = next; b < end; ++b) {
      Trl trl = encoders[b - next].finish();
      storeBlock(si, si.blocks[b], leaves[b], trl, regionCells[b - next]);
    }
  }

  // Writes a finished block: its TRL file and, for a time-varying modality, its frame files.
  void storeBlock(SpanInfo& si, BlockInfo& bi, const OctreeLeaf& leaf, Trl& trl, const std::vector<std::uint8_t>& regionCells) {
    const std::vector<std::uint8_t> payload = blockPayload(trl, regionCells);
    bi.path = leaf.path;
    bi.lo = leaf.lo;
    bi.hi = leaf.hi;
    bi.file = storeFileName(index_, std::size_t(si.first / span_), leaf.path, ".blk");  // the span's index in the modality
    const std::vector<std::uint8_t> file = compressBlock(payload, storeFileIdentity(bi.file, bi.lo, bi.hi));
    bi.bytes = file.size();
    bi.rawBytes = payload.size();
    bi.trlBytes = trl.bytes();
    bi.checksum = fnv1a64(file);
    const glm::dvec3 o(bi.origin(m_.halo));
    if (trl.nonEmptyVoxels()) bi.nonEmpty = Box{trl.nonEmptyVoxels()->lo + o, trl.nonEmptyVoxels()->hi + o};
    si.nonEmpty = unite(si.nonEmpty, bi.nonEmpty);
    writeFile(tmp_ / bi.file, file);
    if (!m_.hasSlices()) return;
    const Dims bd = trl.dims();
    std::optional<CellGrid> region;
    if (in_.region) {
      region.emplace(bd);
      region->flag.assign(regionCells.begin(), regionCells.end());
    }
    std::vector<std::uint64_t> changed;
    if (before_) {  // the TRL's first frame holds every voxel's raw value
      std::visit([&](const auto& v) { crop(v.data(), bpv_, m_.layout.dims, bi.origin(m_.halo), bd, scratchBefore_); },
                 before_->storage());
      changed = FrameBlock::changedCells(scratchBefore_.data(), trl.currentData(), bd, m_.layout.type, coarse_,
                                         region ? &*region : nullptr, m_.halo);
      bi.changedAtStart = !changed.empty();
    }
    if (bi.nonEmpty) writeFrameFiles(tmp_, coarse_, trl, region ? &*region : nullptr, changed, m_.halo, bi);
  }

  const fs::path& tmp_;
  const std::size_t index_;
  const StoreInput& in_;
  const StoreOptions& options_;
  StoredModality m_;
  int span_ = 1;
  std::size_t bpv_ = 1;
  Classifier coarse_;
  bool acrossSpans_ = false;
  std::optional<Volume> before_;  // the raw frame before the span being encoded; empty for the first
  std::vector<std::uint8_t> scratchBefore_;
  std::vector<std::uint8_t> insideVoxels_;  // full grid: the voxels the TRL codes in the region
};

void checkBuildInputs(const std::vector<StoreInput>& inputs, const StoreOptions& options) {
  if (inputs.empty()) throw std::invalid_argument("a block store needs at least one modality");
  if (options.spanFrames < 0) throw std::invalid_argument("span_frames must be >= 0");
}

}  // namespace

BlockStore BlockStore::build(const fs::path& dir, const std::vector<StoreInput>& inputs, const StoreOptions& options,
                             const std::string& fingerprint) {
  const auto start = std::chrono::steady_clock::now();
  checkBuildInputs(inputs, options);  // before the build folder is made
  const fs::path tmp = beginBuild(dir);
  try {
    std::vector<std::vector<StoredModality>> parts{encodeSpans(tmp, inputs, options, [](int) { return true; })};
    return commitBuild(dir, tmp, parts, options, fingerprint,
                       secondsSince(start));
  } catch (...) {
    abandonBuild(tmp);
    throw;
  }
}

fs::path BlockStore::beginBuild(const fs::path& dir) { return prepareBuildFolder(dir); }

void BlockStore::abandonBuild(const fs::path& tmp) {
  std::error_code ec;
  fs::remove_all(tmp, ec);
}

std::vector<StoredModality> BlockStore::encodeSpans(const fs::path& tmp, const std::vector<StoreInput>& inputs,
                                                    const StoreOptions& options, const std::function<bool(int)>& mine) {
  checkBuildInputs(inputs, options);
  std::vector<StoredModality> out;
  for (std::size_t mi = 0; mi < inputs.size(); ++mi) out.push_back(ModalityEncoder(tmp, mi, inputs[mi], options).encode(mine));
  return out;
}

BlockStore BlockStore::commitBuild(const fs::path& dir, const fs::path& tmp,
                                   const std::vector<std::vector<StoredModality>>& parts, const StoreOptions& options,
                                   const std::string& fingerprint, double buildSeconds) {
  StoreManifest manifest;
  manifest.fingerprint = fingerprint;
  manifest.options = options;
  manifest.buildSeconds = buildSeconds;
  if (parts.empty()) throw BlockStoreError(tmp.string() + ": no part of the store was encoded");
  for (std::size_t mi = 0; mi < parts[0].size(); ++mi) {
    StoredModality m = parts[0][mi];
    m.spans.clear();
    for (const auto& part : parts) {
      if (part.size() != parts[0].size() || part[mi].name != m.name || part[mi].frames != m.frames)
        throw BlockStoreError(tmp.string() + ": the parts of the store disagree on modality " + std::to_string(mi));
      m.spans.insert(m.spans.end(), part[mi].spans.begin(), part[mi].spans.end());
    }
    std::sort(m.spans.begin(), m.spans.end(), [](const SpanInfo& a, const SpanInfo& b) { return a.first < b.first; });
    int next = 0;
    for (const SpanInfo& s : m.spans) {
      if (s.first != next)
        throw BlockStoreError(tmp.string() + ": modality '" + m.name + "': the span at frame " + std::to_string(next) +
                              (s.first < next ? " was encoded twice" : " was encoded by no part"));
      next += s.frames;
    }
    if (next != m.frames)
      throw BlockStoreError(tmp.string() + ": modality '" + m.name + "': the span at frame " + std::to_string(next) +
                            " was encoded by no part");
    manifest.modalities.push_back(std::move(m));
  }
  std::ofstream f(tmp / "manifest.json");
  f << manifestJson(manifest).dump(1) << "\n";
  f.close();
  if (!f) throw BlockStoreError((tmp / "manifest.json").string() + ": cannot write the manifest");
  if (fs::exists(dir)) fs::remove_all(dir);  // a store tvcast wrote (prepareBuildFolder)
  fs::rename(tmp, dir);
  BlockStore store;
  store.options_ = manifest.options;
  store.modalities_ = std::move(manifest.modalities);
  store.buildSeconds_ = manifest.buildSeconds;
  store.dir_ = dir;
  return store;
}

std::optional<BlockStore> BlockStore::open(const fs::path& dir, const std::string& fingerprint, std::string* whyNot) {
  auto no = [&](const std::string& why) -> std::optional<BlockStore> {
    if (whyNot) *whyNot = why;
    return std::nullopt;
  };
  const fs::path mp = dir / "manifest.json";
  if (!fs::exists(mp)) return no("no store at " + dir.string());
  if (const std::string why = notAStoreFolder(dir); !why.empty())
    throw BlockStoreError(dir.string() + ": " + why + "; not using it as a block store");
  json j;
  try {
    std::ifstream f(mp);
    j = json::parse(f);
  } catch (const std::exception& e) {
    return no(mp.string() + ": unreadable (" + e.what() + ")");
  }
  if (j.value("encoder_version", -1) != kEncoderVersion)
    return no(mp.string() + ": /encoder_version " + std::to_string(j.value("encoder_version", -1)) +
              " is not this encoder's " + std::to_string(kEncoderVersion));
  if (j.value("tvcast_version", "") != TVCAST_VERSION)
    return no(mp.string() + ": /tvcast_version " + j.value("tvcast_version", "?") + " is not this build's " + TVCAST_VERSION);
  if (j.value("fingerprint", "") != fingerprint) return no(mp.string() + ": built from other inputs (/fingerprint)");
  if (const std::string why = manifestChecksumProblem(j); !why.empty()) return no(mp.string() + ": " + why);
  try {
    StoreManifest m = parseManifest(j, "block store " + dir.string() + ": manifest.json");
    BlockStore s;
    s.dir_ = dir;
    s.options_ = m.options;
    s.buildSeconds_ = m.buildSeconds;
    s.modalities_ = std::move(m.modalities);
    return s;
  } catch (const BlockStoreError& e) {
    return no(e.what());
  }
}

std::uint64_t BlockStore::fileBytes() const {
  std::uint64_t n = 0;
  for (const auto& m : modalities_)
    for (const auto& s : m.spans)
      for (const auto& b : s.blocks) {
        n += b.bytes + (b.base ? b.base->bytes : 0);
        for (const auto& f : b.slices) n += f.bytes;
      }
  return n;
}

std::size_t BlockStore::blockCount() const {
  std::size_t n = 0;
  for (const auto& m : modalities_)
    for (const auto& s : m.spans) n += s.blocks.size();
  return n;
}

namespace {

// The `bytes` bytes of a file the store wrote (a name the manifest's reader checked: inside the
// store), with one open, one stat and as few reads as it takes (the out-of-core renderers read
// thousands of small files); BlockStoreError saying why not, `what` naming the file.
UninitializedVector<std::uint8_t> readWholeFile(const fs::path& p, std::uint64_t bytes, const std::string& what) {
  const int fd = ::open(p.c_str(), O_RDONLY | O_NOFOLLOW | O_CLOEXEC);
  if (fd < 0) {
    const int e = errno;
    if (e == ELOOP) throw BlockStoreError(what + ": a symbolic link, not a file the store wrote");
    if (e == ENOENT) throw BlockStoreError(what + ": missing");
    throw BlockStoreError(what + ": cannot be opened (" + std::strerror(e) + ")");
  }
  const struct Closer {
    int fd;
    ~Closer() { ::close(fd); }
  } closer{fd};
  struct stat st {};
  if (::fstat(fd, &st) != 0 || !S_ISREG(st.st_mode)) throw BlockStoreError(what + ": not a regular file");
  if (std::uint64_t(st.st_size) != bytes)
    throw BlockStoreError(what + ": " + std::to_string(st.st_size) + " bytes, the manifest says " +
                          std::to_string(bytes) + " (truncated or replaced)");
  UninitializedVector<std::uint8_t> out(static_cast<std::size_t>(bytes));  // read in full below
  for (std::size_t got = 0; got < out.size();) {
    const ssize_t n = ::pread(fd, out.data() + got, out.size() - got, off_t(got));
    if (n < 0 && errno == EINTR) continue;
    if (n <= 0) throw BlockStoreError(what + ": cannot be read");
    got += std::size_t(n);
  }
  return out;
}

}  // namespace

std::string BlockStore::describe(int mi, int span, int block, const std::string& file) const {
  const StoredModality& m = modalities_.at(std::size_t(mi));
  const BlockInfo& b = m.spans.at(std::size_t(span)).blocks.at(std::size_t(block));
  return "block store " + dir_.string() + ": " + file + " (modality '" + m.name + "', span " + std::to_string(span) +
         ", octree path " + b.path + ")";
}

UninitializedVector<std::uint8_t> BlockStore::readPayload(const StoredFile& sf, const BlockInfo& block,
                                                          const std::string& what) const {
  const UninitializedVector<std::uint8_t> bytes = readWholeFile(dir_ / sf.file, sf.bytes, what);
  if (fnv1a64(bytes) != sf.checksum) throw BlockStoreError(what + ": checksum mismatch (corrupted)");
  // The header: magic, identity, payload size.
  std::uint16_t len = 0;
  if (bytes.size() < sizeof kBlockMagic + 2 || std::memcmp(bytes.data(), kBlockMagic, sizeof kBlockMagic) != 0)
    throw BlockStoreError(what + ": not a tvcast store file");
  std::memcpy(&len, bytes.data() + sizeof kBlockMagic, 2);
  const std::size_t head = sizeof kBlockMagic + 2 + len + 8;
  if (bytes.size() < head) throw BlockStoreError(what + ": its header is cut off");
  const std::string identity(reinterpret_cast<const char*>(bytes.data()) + sizeof kBlockMagic + 2, len);
  const std::string expected = storeFileIdentity(sf.file, block.lo, block.hi);
  if (identity != expected)
    throw BlockStoreError(what + ": the file says it is '" + identity + "', the manifest's entry is '" + expected + "'");
  std::uint64_t raw = 0;
  std::memcpy(&raw, bytes.data() + head - 8, 8);
  if (raw != sf.rawBytes) throw BlockStoreError(what + ": payload size differs from the manifest's");
  const unsigned long long framed = ZSTD_getFrameContentSize(bytes.data() + head, bytes.size() - head);
  if (framed != raw || raw > physicalMemory()) throw BlockStoreError(what + ": its compressed payload does not have the size it says");
  UninitializedVector<std::uint8_t> payload(static_cast<std::size_t>(raw));  // decompressed in full below
  // A decompression context per thread, kept: ZSTD_decompress makes and frees one per call.
  thread_local const std::unique_ptr<ZSTD_DCtx, std::size_t (*)(ZSTD_DCtx*)> dctx(ZSTD_createDCtx(), &ZSTD_freeDCtx);
  if (!dctx) throw BlockStoreError(what + ": no memory to decompress it");
  const std::size_t n =
      ZSTD_decompressDCtx(dctx.get(), payload.data(), payload.size(), bytes.data() + head, bytes.size() - head);
  if (ZSTD_isError(n) || n != raw) throw BlockStoreError(what + ": cannot be decompressed");
  return payload;
}

std::shared_ptr<FrameBlock> BlockStore::readBase(int mi, int span, int block) const {
  const StoredModality& m = modalities_.at(std::size_t(mi));
  const BlockInfo& b = m.spans.at(std::size_t(span)).blocks.at(std::size_t(block));
  if (!b.base) throw std::logic_error("BlockStore::readBase: block " + b.file + " has no frame files");
  const std::string what = describe(mi, span, block, "block base " + b.base->file);
  const UninitializedVector<std::uint8_t> payload = readPayload(*b.base, b, what);
  try {
    return FrameBlock::fromBase(payload, m.blockVoxels(b), m.layout.type,
                                m.spans.at(std::size_t(span)).frames, m.region);
  } catch (const std::exception& e) {
    throw BlockStoreError(what + ": " + e.what());
  }
}

void BlockStore::readSlice(int mi, int span, int block, int t, FrameBlock& into) const {
  const BlockInfo& b = modalities_.at(std::size_t(mi)).spans.at(std::size_t(span)).blocks.at(std::size_t(block));
  if (t < 0 || std::size_t(t) >= b.slices.size())
    throw std::logic_error("BlockStore::readSlice: block " + b.file + " has no slice of frame " + std::to_string(t));
  const std::string what = describe(mi, span, block, "frame slice " + b.slices[std::size_t(t)].file);
  const UninitializedVector<std::uint8_t> payload = readPayload(b.slices[std::size_t(t)], b, what);
  try {
    into.applySlice(t, payload);
  } catch (const std::exception& e) {
    throw BlockStoreError(what + ": " + e.what());
  }
}

LoadedBlock BlockStore::read(int mi, int span, int block) const {
  const StoredModality& m = modalities_.at(std::size_t(mi));
  const BlockInfo& b = m.spans.at(std::size_t(span)).blocks.at(std::size_t(block));
  const std::string what = describe(mi, span, block, "block " + b.file);
  const UninitializedVector<std::uint8_t> payload = readPayload(b, b, what);
  LoadedBlock out;
  try {
    if (payload.size() < 8) throw std::runtime_error("no region entry");
    // The payload is the TRL image, then the length and bytes of the block's cells of the region.
    const Dims bd = m.blockVoxels(b);
    const std::uint64_t regionBytes = m.region ? CellGrid::cellDims(bd).count() : 0;
    if (payload.size() < regionBytes + 8) throw std::runtime_error("the region's cells are cut off");
    const std::size_t trlBytes = payload.size() - regionBytes - 8;
    std::uint64_t stored = 0;
    std::memcpy(&stored, payload.data() + trlBytes, 8);
    if (stored != regionBytes) throw std::runtime_error("the region's cells have the wrong size");
    out.trl = TrlCodec::deserialize({payload.data(), trlBytes});
    out.regionCells.assign(payload.begin() + std::ptrdiff_t(trlBytes + 8), payload.end());
    for (const std::uint8_t c : out.regionCells)
      if (c > kCellPartial) throw std::runtime_error("a cell of the region has a bad state");
    if (!(out.trl.dims() == bd) || out.trl.type() != m.layout.type)
      throw std::runtime_error("its grid is not the manifest's");
    const int frames = m.spans.at(std::size_t(span)).frames;
    if (out.trl.frames() != frames) throw std::runtime_error("its frames are not the span's");
  } catch (const BlockStoreError&) {
    throw;
  } catch (const std::exception& e) {
    throw BlockStoreError(what + ": " + e.what());
  }
  return out;
}

}  // namespace tvcast
