#include "ooc/frame_block.h"

#include <algorithm>
#include <bit>
#include <cstring>
#include <stdexcept>

#include "core/byte_io.h"
#include "core/ranked_bits.h"
#include "trl/cell_grid.h"

namespace tvcast {

namespace {

constexpr std::uint32_t kBaseMagic = 0x42465654;   // "TVFB"
constexpr std::uint32_t kSliceMagic = 0x53465654;  // "TVFS"

// Calls one(index) for every set bit, ascending, except in a word whose 64 bits are all set:
// there all(first) once, for indices first .. first + 63.
template <class Words, class One, class All>
void forEachBitOrWord(const Words& bits, const One& one, const All& all) {
  for (std::size_t w = 0; w < bits.size(); ++w) {
    if (bits[w] == ~std::uint64_t(0)) {
      all(w * 64);
      continue;
    }
    for (std::uint64_t b = bits[w]; b; b &= b - 1) one(w * 64 + std::size_t(std::countr_zero(b)));
  }
}

// Calls fn(index) for every set bit, ascending (a whole word in a plain loop).
template <class Words, class Fn>
void forEachBit(const Words& bits, const Fn& fn) {
  forEachBitOrWord(bits, fn, [&](std::size_t first) {
    for (std::size_t i = first; i < first + 64; ++i) fn(i);
  });
}

}  // namespace

std::vector<std::uint8_t> FrameBlock::basePayload(const Trl& trl, const CellActivity& a,
                                                  const std::vector<std::uint8_t>& regionCells,
                                                  const std::vector<std::uint64_t>& changedAtStart) {
  if (trl.cursorFrame() != 0 || a.cursor != 0) throw std::logic_error("FrameBlock::basePayload: cursors not at frame 0");
  ByteWriter w;
  w.pod(kBaseMagic);
  w.pod(trl.dims());
  w.pod(std::int32_t(trl.type()));
  w.pod(std::int32_t(a.frames));
  w.bytes(trl.currentData(), trl.dims().count() * bytesPerVoxel(trl.type()));
  std::visit([&](const auto& d) { w.array(d.changing); }, trl.data());
  std::vector<std::uint16_t> lastActive(a.cells.count(), CellActivity::kNever);
  forEachBit(a.everActiveBits, [&](std::size_t c) { lastActive[c] = a.stateOf(c).lastActive; });
  w.array(lastActive);
  w.array(a.hasEvents);
  w.array(regionCells);
  w.array(changedAtStart);
  return std::move(w.out);
}

namespace {

// Per cell of a grid of voxels d: whether one of the voxels i - r .. i + 1 + r (each axis, clipped
// to the grid) changed. Separable OR of the changed voxels over the windows, axis by axis.
template <class T>
std::vector<std::uint8_t> cellsWithChangedStencil(const T* before, const T* now, const Dims& d, int r) {
  std::vector<std::uint8_t> v(d.count());
  for (std::size_t i = 0; i < v.size(); ++i) v[i] = before[i] != now[i];
  const Dims cells = CellGrid::cellDims(d);
  // Along x into (cells.x, d.y, d.z), then y into (cells.x, cells.y, d.z), then z into the cells.
  auto window = [&](const std::uint8_t* in, int n, std::size_t stride, int i) {
    std::uint8_t any = 0;
    for (int a = std::max(i - r, 0), e = std::min(i + 1 + r, n - 1); a <= e; ++a) any |= in[std::size_t(a) * stride];
    return any;
  };
  std::vector<std::uint8_t> x(std::size_t(cells.x) * std::size_t(d.y) * std::size_t(d.z));
  for (int k = 0; k < d.z; ++k)
    for (int j = 0; j < d.y; ++j)
      for (int i = 0; i < cells.x; ++i)
        x[(std::size_t(k) * std::size_t(d.y) + std::size_t(j)) * std::size_t(cells.x) + std::size_t(i)] =
            window(v.data() + d.linear(0, j, k), d.x, 1, i);
  std::vector<std::uint8_t> y(std::size_t(cells.x) * std::size_t(cells.y) * std::size_t(d.z));
  for (int k = 0; k < d.z; ++k)
    for (int j = 0; j < cells.y; ++j)
      for (int i = 0; i < cells.x; ++i)
        y[(std::size_t(k) * std::size_t(cells.y) + std::size_t(j)) * std::size_t(cells.x) + std::size_t(i)] =
            window(x.data() + std::size_t(k) * std::size_t(d.y) * std::size_t(cells.x) + std::size_t(i), d.y,
                   std::size_t(cells.x), j);
  std::vector<std::uint8_t> c(cells.count());
  const std::size_t plane = std::size_t(cells.x) * std::size_t(cells.y);
  for (int k = 0; k < cells.z; ++k)
    for (std::size_t p = 0; p < plane; ++p) c[std::size_t(k) * plane + p] = window(y.data() + p, d.z, plane, k);
  return c;
}

template <class T>
std::vector<std::uint64_t> changedTyped(const T* before, const T* now, const Dims& d, const Classifier& cl,
                                        const CellGrid* region, int stencil) {
  const Dims cells = CellGrid::cellDims(d);
  const std::vector<std::uint8_t> stencilChanged = cellsWithChangedStencil(before, now, d, stencil);
  std::vector<std::uint64_t> bits((cells.count() + 63) / 64, 0);
  bool any = false;
  for (int k = 0; k < cells.z; ++k)
    for (int j = 0; j < cells.y; ++j)
      for (int i = 0; i < cells.x; ++i) {
        const std::size_t cell = cells.linear(i, j, k);
        if (!stencilChanged[cell]) continue;
        if (region && !region->at(cell)) continue;
        std::size_t o[8];
        CellGrid::corners(d, i, j, k, o);
        float blo = float(before[o[0]]), bhi = blo, nlo = float(now[o[0]]), nhi = nlo;
        for (int c = 1; c < 8; ++c) {
          blo = std::min(blo, float(before[o[c]])), bhi = std::max(bhi, float(before[o[c]]));
          nlo = std::min(nlo, float(now[o[c]])), nhi = std::max(nhi, float(now[o[c]]));
        }
        if (!cl.mayContribute(blo, bhi) && !cl.mayContribute(nlo, nhi)) continue;
        bits[cell >> 6] |= std::uint64_t(1) << (cell & 63);
        any = true;
      }
  if (!any) bits.clear();
  return bits;
}

}  // namespace

std::vector<std::uint64_t> FrameBlock::changedCells(const void* before, const void* now, const Dims& d, VoxelType type,
                                                    const Classifier& cl, const CellGrid* region, int stencil) {
  switch (type) {
    case VoxelType::UInt8:
      return changedTyped(static_cast<const std::uint8_t*>(before), static_cast<const std::uint8_t*>(now), d, cl, region, stencil);
    case VoxelType::UInt16:
      return changedTyped(static_cast<const std::uint16_t*>(before), static_cast<const std::uint16_t*>(now), d, cl, region, stencil);
    case VoxelType::Float32:
      return changedTyped(static_cast<const float*>(before), static_cast<const float*>(now), d, cl, region, stencil);
  }
  return {};
}

std::vector<std::uint8_t> FrameBlock::slicePayload(const Trl& trl, const CellActivity& a) {
  const int t = trl.cursorFrame();
  if (a.cursor != t) throw std::logic_error("FrameBlock::slicePayload: the TRL and the activity are at different frames");
  ByteWriter w;
  w.pod(kSliceMagic);
  w.pod(std::int32_t(t));
  const std::size_t bpv = bytesPerVoxel(trl.type());
  const auto* values = static_cast<const std::uint8_t*>(trl.currentData());
  std::visit([&](const auto& d) { forEachBit(d.changing, [&](std::size_t v) { w.bytes(values + v * bpv, bpv); }); },
             trl.data());
  // Frames in one byte while the span has at most 255 (as the TRL's).
  forEachBit(a.hasEvents, [&](std::size_t c) {
    const std::uint16_t next = a.stateOf(c).next;
    if (a.frames > 255) w.pod(next);
    else w.pod(std::uint8_t(next));
  });
  w.bytes(a.liveBits.data(), a.liveBits.size() * sizeof(std::uint64_t));
  return std::move(w.out);
}

std::shared_ptr<FrameBlock> FrameBlock::fromBase(std::span<const std::uint8_t> base, const Dims& voxels, VoxelType type,
                                                 int spanFrames, bool region) {
  ByteReader r{base, "the block's base"};
  if (r.pod<std::uint32_t>() != kBaseMagic) throw std::runtime_error("not a block base");
  auto fb = std::make_shared<FrameBlock>();
  fb->dims_ = r.pod<Dims>();
  fb->type_ = VoxelType(r.pod<std::int32_t>());
  const int frames = r.pod<std::int32_t>();
  if (!(fb->dims_ == voxels) || fb->type_ != type) throw std::runtime_error("its grid is not the manifest's");
  if (frames != spanFrames) throw std::runtime_error("its frames are not the span's");
  const std::size_t nv = voxels.count(), bpv = bytesPerVoxel(type);
  const std::uint8_t* values = r.bytes(nv * bpv);
  fb->values_.assign(values, values + nv * bpv);
  r.array(fb->changing_, (nv + 63) / 64);
  CellActivity& a = fb->activity_;
  a.cells = CellGrid::cellDims(voxels);
  a.frames = frames;
  a.cursor = -1;
  const std::size_t nc = a.cells.count(), cellWords = (nc + 63) / 64;
  std::vector<std::uint16_t> lastActive;
  r.array(lastActive, nc);
  r.array(a.hasEvents, cellWords);
  std::vector<std::uint8_t> regionCells;
  r.array(regionCells, nc);
  r.array(fb->changedAtStart_, cellWords);
  if (fb->changing_.size() != (nv + 63) / 64 || lastActive.size() != nc || a.hasEvents.size() != cellWords ||
      regionCells.size() != (region ? nc : 0) || (!fb->changedAtStart_.empty() && fb->changedAtStart_.size() != cellWords) ||
      !r.done())
    throw std::runtime_error("the block's base arrays do not fit its grid");
  // The states of the cells with events, by rank (CellActivity::state); a cell ever active without
  // events is active to the span's end.
  a.everActiveBits.assign(cellWords, 0);
  a.state.resize(fillRankBase(a.hasEvents, a.rankBase));
  std::size_t rank = 0;
  for (std::size_t c = 0; c < nc; ++c) {
    const bool events = (a.hasEvents[c >> 6] >> (c & 63)) & 1u;
    if (lastActive[c] == CellActivity::kNever) {
      if (events) throw std::runtime_error("the block's base has changes of a cell never active");
      continue;
    }
    if (lastActive[c] >= frames) throw std::runtime_error("the block's base has a cell active after the span");
    a.everActiveBits[c >> 6] |= std::uint64_t(1) << (c & 63);
    if (events) a.state[rank++] = {std::uint16_t(frames), lastActive[c]};
    else if (lastActive[c] != frames - 1)
      throw std::runtime_error("the block's base has a cell without changes that stops being active");
  }
  a.liveBits.assign(cellWords, 0);
  fb->changingCount_ = countSetBits(fb->changing_);
  fb->eventCells_ = countSetBits(a.hasEvents);
  for (const std::uint8_t c : regionCells)
    if (c > kCellPartial) throw std::runtime_error("a cell of the region has a bad state");
  if (region) {
    auto g = std::make_shared<CellGrid>(voxels);
    g->flag.assign(regionCells.begin(), regionCells.end());
    fb->region_ = std::move(g);
  }
  return fb;
}

void FrameBlock::applySlice(int t, std::span<const std::uint8_t> slice) {
  ByteReader r{slice, "the block's slice of frame " + std::to_string(t)};
  if (r.pod<std::uint32_t>() != kSliceMagic) throw std::runtime_error("not a block slice");
  if (r.pod<std::int32_t>() != t) throw std::runtime_error("the slice is of another frame");
  CellActivity& a = activity_;
  const std::size_t bpv = bytesPerVoxel(type_);
  const std::uint8_t* changed = r.bytes(changingCount_ * bpv);
  const std::size_t frameBytes = a.frames > 255 ? 2 : 1;
  const std::uint8_t* nexts = r.bytes(eventCells_ * frameBytes);
  const std::uint8_t* live = r.bytes(a.liveBits.size() * sizeof(std::uint64_t));
  if (!r.done()) throw std::runtime_error("the slice has trailing bytes");
  // The changing voxels' values, in voxel order; a word whose 64 voxels all change takes its 64
  // values in one copy.
  const auto placeValues = [&]<std::size_t B>() {  // B = bpv, a constant for the copies
    std::uint8_t* values = values_.data();
    std::size_t i = 0;
    forEachBitOrWord(
        changing_, [&](std::size_t v) { std::memcpy(values + v * B, changed + B * i++, B); },
        [&](std::size_t v) {
          std::memcpy(values + v * B, changed + B * i, 64 * B);
          i += 64;
        });
  };
  if (bpv == 1) placeValues.template operator()<1>();
  else if (bpv == 2) placeValues.template operator()<2>();
  else placeValues.template operator()<4>();
  // The next relevant change of every cell with events, in cell order: their states' order.
  bool bad = false;
  CellActivity::State* state = a.state.data();
  for (std::size_t i = 0; i < eventCells_; ++i) {
    std::uint16_t n = nexts[i];
    if (frameBytes == 2) std::memcpy(&n, nexts + 2 * i, 2);
    bad |= int(n) <= t || int(n) > a.frames;
    state[i].next = n;
  }
  if (bad) throw std::runtime_error("the slice has a change outside the span");
  std::memcpy(a.liveBits.data(), live, a.liveBits.size() * sizeof(std::uint64_t));
  anyLive_ = false;
  for (std::size_t w = 0; w < a.liveBits.size(); ++w) {
    anyLive_ = anyLive_ || a.liveBits[w] != 0;
    bad |= (a.liveBits[w] & ~a.everActiveBits[w]) != 0;  // the casters read a live cell's state
  }
  if (bad) throw std::runtime_error("the slice has a live cell that is never active");
  a.cursor = t;
}

std::size_t FrameBlock::bytes() const {
  return values_.size() + (changing_.size() + changedAtStart_.size()) * 8 + activity_.state.size() * sizeof(CellActivity::State) +
         (activity_.liveBits.size() + activity_.hasEvents.size() + activity_.everActiveBits.size()) * 8 +
         activity_.rankBase.size() * 4 + (region_ ? region_->flag.size() : 0);
}

Classifier coarseClassifier(const TransferFunction& tf, ValueRange domain, VoxelType type) {
  TransferFunction coarse = tf;
  if (type == VoxelType::UInt8) domain = {0.0, 255.0};
  coarse.opacity = {{domain.lo, 1.0}, {domain.hi, 1.0}};
  return Classifier(coarse, 1.0, domain, 2);
}

}  // namespace tvcast
