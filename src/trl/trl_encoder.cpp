#include "trl/trl_encoder.h"

#include <algorithm>
#include <climits>
#include <cmath>
#include <cstring>
#include <limits>
#include <stdexcept>

#include "core/ascending_indices.h"
#include "core/huge_page_pool.h"
#include "core/parallel.h"
#include "core/uninitialized_allocator.h"
#include "trl/row_box.h"

namespace tvcast {

namespace {

// One voxel type's encoding state.
template <class T>
struct Typed {
  Dims dims;
  std::size_t nv = 0;
  int nf = 0, span = 0, t = 0;
  double thr = 0, tolerance = 0;
  int reach = 1;  // voxels from a non-empty one that a contributing sample may read
  TransferFunction tf;
  std::vector<std::uint8_t> inside;  // empty: no region
  TrlData<T> d;
  UninitializedVector<T> coded;  // decoded value at the frame being read
  // Voxels are coded and grouped in fixed chunks of kChunkVoxels (whole 64-voxel words), by the
  // threads: the TRL does not depend on their number.
  static constexpr std::size_t kChunkVoxels = std::size_t(1) << 18;
  std::size_t chunks = 0;
  // The coded changes of chunk c at frame t, at c * nf + t: the voxels (ascending) and their new
  // values, in that order. Grown in buffers of the coding thread's and copied at their final size
  // into the pool (huge pages): grown on the heap, the lists of a grid that changes much (fireball's
  // 1.4 M changes) spent a good part of its build in growth and page faults.
  struct FrameChanges {
    BasicAscendingIndices<PoolAllocator<std::uint8_t>> voxels;
    std::vector<T, PoolAllocator<T>> values;
    explicit FrameChanges(HugePagePool* pool) : voxels(PoolAllocator<std::uint8_t>(pool)), values(PoolAllocator<T>(pool)) {}
  };
  HugePagePool changesPool;
  std::vector<FrameChanges> changes;
  // A coding thread's working buffers, shared by every encoder on the thread and kept (at most a
  // chunk's worth: the out-of-core store runs hundreds of block encoders at once): a chunk's
  // changes as they are coded (then copied into the pool), its voxels' counts of changes and its
  // changing voxels' next codes. A whole grid's build reserves them on huge pages at a whole
  // chunk's size (8 MiB a thread for 8-bit voxels), fresh small pages being slow to touch
  // (docs/trl.md).
  struct ThreadBuffers {
    BasicAscendingIndices<LargeAllocator<std::uint8_t>> voxels;
    LargeVector<T> values;
    LargeVector<std::uint16_t> counts;
    LargeVector<std::uint32_t> fill;
    bool onHugePages = false;
  };
  ThreadBuffers& threadBuffers() const {
    thread_local ThreadBuffers b;
    if (wholeGrid && !b.onHugePages) {
      b.onHugePages = true;
      b.voxels = {};
      b.voxels.reserveBytes(roundedToHugePages(kChunkVoxels + 8));  // a chunk's gaps: a byte each, the first up to 5
      b.values = {};
      b.values.reserve(roundedToHugePages(kChunkVoxels * sizeof(T)) / sizeof(T));
      b.counts = {};
      reserveOnHugePages(b.counts, kChunkVoxels);
      b.fill = {};
      reserveOnHugePages(b.fill, kChunkVoxels);
    }
    return b;
  }
  // The frame being read, per chunk: what its changes not coded cost and the change of the count
  // of selected voxels.
  struct alignas(64) ChunkStats {
    double maxErr = 0.0, sumSq = 0.0;
    std::int64_t selected = 0;
  };
  std::vector<ChunkStats> chunkOut;
  int threads = 0;
  bool wholeGrid = false;  // TrlEncoder's
  double maxErr = 0.0, sumSq = 0.0;
  // Voxel classes of the decoded values: bit 0 non-empty, bit 1 selected (a table for integers).
  std::vector<std::uint8_t> table;
  // Per chunk, the boxes of its voxels whose decoded value is non-empty, and selected, at some
  // frame: every voxel classified at frame 0, then each coded change (an uncoded one keeps its
  // class), so no per-voxel record of the classes is kept.
  struct alignas(64) ChunkBoxes {
    RowBox nonEmpty, selected;
    void add(std::size_t v, std::uint8_t cls, const Dims& d) {
      if (cls & 1) nonEmpty.add(v, d);
      if (cls & 2) selected.add(v, d);
    }
  };
  std::vector<ChunkBoxes> boxes;
  std::int64_t selectedNow = 0;    // decoded voxels selected at the frame being read
  std::size_t selectedValues = 0;

  std::uint8_t classOf(T x) const {
    if constexpr (std::is_integral_v<T>) return table[std::size_t(x)];
    else return double(x) < thr ? 0 : (tf.selected(double(x)) ? 3 : 1);
  }

  void init() {
    nv = dims.count();
    thr = tf.emptyThreshold;
    reach = tf.usesGradient() ? 2 : 1;
    chunks = (nv + kChunkVoxels - 1) / kChunkVoxels;
    changes.assign(chunks * std::size_t(nf), FrameChanges(&changesPool));
    chunkOut.resize(chunks);
    boxes.resize(chunks);
    if constexpr (std::is_integral_v<T>) {
      table.resize(std::size_t(std::numeric_limits<T>::max()) + 1);
      for (std::size_t x = 0; x < table.size(); ++x)
        table[x] = double(x) < thr ? 0 : (tf.selected(double(x)) ? 3 : 1);
    }
  }

  // Whether a sample that contributes may read voxel v at this frame: a voxel inside the region
  // whose raw value is non-empty lies within `reach` voxels on every axis (docs/exactness.md §6-7;
  // 1: v shares an interpolation cell with it; 2 when the samples' gradients read one voxel more).
  bool besideNonEmpty(const T* x, const std::uint8_t* in, std::size_t v) const {
    const std::size_t plane = std::size_t(dims.x) * std::size_t(dims.y);
    const int i = int(v % std::size_t(dims.x)), j = int((v / std::size_t(dims.x)) % std::size_t(dims.y));
    const int k = int(v / plane);
    for (int c = std::max(k - reach, 0); c <= std::min(k + reach, dims.z - 1); ++c)
      for (int b = std::max(j - reach, 0); b <= std::min(j + reach, dims.y - 1); ++b)
        for (int a = std::max(i - reach, 0); a <= std::min(i + reach, dims.x - 1); ++a) {
          const std::size_t u = dims.linear(a, b, c);
          if ((!in || in[u]) && !(double(x[u]) < thr)) return true;
        }
    return false;
  }

  // Whether voxels a[0..kRun) equal b[0..kRun) (==, as the per-voxel test). Integers: their
  // bytes, by the C library's vectorized memcmp (g++ 12 leaves a loop of bools scalar); floats:
  // == lane by lane (NaN differs, -0 equals 0), a reduction the compiler vectorizes.
  static constexpr std::size_t kRun = 64;
  static bool sameRun(const T* a, const T* b) {
    if constexpr (std::is_integral_v<T>) {
      return std::memcmp(a, b, kRun * sizeof(T)) == 0;
    } else {
      unsigned differ = 0;
      for (std::size_t i = 0; i < kRun; ++i) differ |= a[i] == b[i] ? 0u : 1u;
      return differ == 0;
    }
  }

  // Codes the changes of frame t (> 0) of the voxels of chunk c into chunkOut[c]. Not coded: a
  // change that leaves the voxel empty while no voxel it shares a cell with is non-empty (so every
  // voxel of a cell that may contribute decodes to its raw value), and with a tolerance a small
  // change that keeps the voxel on its side of the threshold.
  void codeChunk(const T* x, std::size_t c) {
    const std::uint8_t* in = inside.empty() ? nullptr : inside.data();
    // A span's first frame: every voxel restarts from its raw value (outside the region too,
    // so that the span decodes as if encoded alone).
    const bool restart = span > 0 && t % span == 0;
    ThreadBuffers& own = threadBuffers();
    BasicAscendingIndices<LargeAllocator<std::uint8_t>>& voxels = own.voxels;
    LargeVector<T>& values = own.values;
    voxels.clear();
    values.clear();
    ChunkStats& st = chunkOut[c];
    st = ChunkStats{};
    const std::size_t v1 = std::min(nv, (c + 1) * kChunkVoxels);
    for (std::size_t r = c * kChunkVoxels; r < v1; r += kRun) {
      const std::size_t r1 = std::min(v1, r + kRun);
      if (r1 - r == kRun && sameRun(x + r, coded.data() + r)) continue;  // most runs do not change
      codeRun(x, in, restart, r, r1, voxels, values, st, boxes[c]);
    }
    FrameChanges& o = changes[c * std::size_t(nf) + std::size_t(t)];
    o.voxels.assign(voxels);
    o.values.assign(values.begin(), values.end());
  }

  // codeChunk's step for the voxels r..r1 - 1 of a run (at most kRun, in one chunk): each changed
  // voxel's change coded or not (codeVoxel), the coded ones appended together, with their classes'
  // boxes (addToBoxes).
  void codeRun(const T* x, const std::uint8_t* in, bool restart, std::size_t r, std::size_t r1,
               BasicAscendingIndices<LargeAllocator<std::uint8_t>>& voxels, LargeVector<T>& values, ChunkStats& st,
               ChunkBoxes& box) {
    std::uint32_t idx[kRun];
    T val[kRun];
    std::uint8_t cls[kRun];
    std::size_t n = 0;
    unsigned any = 0;
    for (std::size_t v = r; v < r1; ++v) {
      if (x[v] == coded[v]) continue;
      std::uint8_t c;
      if (!codeVoxel(x, in, restart, v, st, c)) continue;
      idx[n] = std::uint32_t(v);
      val[n] = x[v];
      cls[n++] = c;
      any |= c;
    }
    if (!n) return;
    voxels.pushAll(idx, n);
    values.insert(values.end(), val, val + n);
    addToBoxes(idx, cls, n, any, box);
  }

  // The classes cls[e] of voxels idx[e] (ascending, e < n, their classes ORed in `any`) added to
  // `box`: within one row its first and last voxel of each class give the same box as all of them.
  void addToBoxes(const std::uint32_t* idx, const std::uint8_t* cls, std::size_t n, unsigned any, ChunkBoxes& box) const {
    if (!any) return;
    const std::size_t rowLength = std::size_t(dims.x);
    if (idx[0] / rowLength != idx[n - 1] / rowLength) {
      for (std::size_t e = 0; e < n; ++e) box.add(idx[e], cls[e], dims);
      return;
    }
    for (std::uint8_t bit = 1; bit <= 2; bit <<= 1) {
      if (!(any & bit)) continue;
      std::size_t first = 0, last = n - 1;
      while (!(cls[first] & bit)) ++first;
      while (!(cls[last] & bit)) --last;
      box.add(idx[first], bit, dims);
      box.add(idx[last], bit, dims);
    }
  }

  // Whether voxel v's change (x[v] != coded[v]) is coded; if so, coded[v] takes it and `cls` is
  // its class.
  bool codeVoxel(const T* x, const std::uint8_t* in, bool restart, std::size_t v, ChunkStats& st, std::uint8_t& cls) {
    const T cv0 = coded[v];
    const bool out = in && !in[v];
    if (!restart) {
      // Outside the region: empty, its changes are not coded, unless a shaded sample inside
      // may read it.
      if (out && (reach < 2 || !besideNonEmpty(x, in, v))) return false;
      const double xv = double(x[v]), cv = double(cv0);
      // Both empty: an integer's class bit 0 (the table's, no conversion); with no tolerance a
      // change is never small, the values differing.
      bool bothEmpty;
      if constexpr (std::is_integral_v<T>) bothEmpty = !((classOf(x[v]) | classOf(cv0)) & 1);
      else bothEmpty = xv < thr && cv < thr;
      const bool small = tolerance > 0 && std::abs(xv - cv) <= tolerance && (xv < thr) == (cv < thr);
      const bool hidden = !out && bothEmpty && !besideNonEmpty(x, in, v);
      if (small || hidden) {  // not coded: the decoded value stays
        const double err = std::abs(xv - cv);
        st.maxErr = std::max(st.maxErr, err);
        st.sumSq += err * err;
        return false;
      }
    }
    cls = out ? 0 : classOf(x[v]);
    st.selected += std::int64_t(cls >> 1) - std::int64_t(out ? 0 : classOf(cv0) >> 1);
    coded[v] = x[v];
    return true;
  }

  // Frame 0, chunk by chunk on the threads: the values (the TRL's and the decoded ones, both
  // first touched there), the boxes of the voxels non-empty and selected, and the selected count.
  void firstFrame(const T* x) {
    const std::uint8_t* in = inside.empty() ? nullptr : inside.data();
    if (wholeGrid) reserveOnHugePages(d.current, nv);
    d.current.resize(nv);
    reserveOnHugePages(coded, nv);  // a temporary (freed at finish)
    coded.resize(nv);
    std::vector<std::int64_t> selected(chunks, 0);
    forEachIndex(int(chunks), threads, [&](int ci) {
      const std::size_t c = std::size_t(ci), v0 = c * kChunkVoxels, v1 = std::min(nv, v0 + kChunkVoxels);
      std::copy(x + v0, x + v1, d.current.data() + v0);
      std::copy(x + v0, x + v1, coded.data() + v0);
      selected[c] = classifyRuns(x, in, v0, v1, boxes[c]);
    });
    for (const std::int64_t n : selected) selectedNow += n;
  }

  // Adds the classes of voxels v0..v1 (ascending) to `box`, a run of kRun at a time (addToBoxes),
  // and returns how many are selected.
  std::int64_t classifyRuns(const T* x, const std::uint8_t* in, std::size_t v0, std::size_t v1, ChunkBoxes& box) const {
    std::int64_t n = 0;
    std::uint8_t cls[kRun];
    std::uint32_t idx[kRun];
    for (std::size_t r = v0; r < v1; r += kRun) {
      const std::size_t len = std::min(kRun, v1 - r);
      unsigned any = 0, count = 0;
      for (std::size_t i = 0; i < len; ++i) {
        cls[i] = in && !in[r + i] ? 0 : classOf(x[r + i]);
        any |= cls[i];
        count += cls[i] >> 1;
      }
      n += count;
      if (!any) continue;
      for (std::size_t i = 0; i < len; ++i) idx[i] = std::uint32_t(r + i);
      addToBoxes(idx, cls, len, any, box);
    }
    return n;
  }

  void add(const T* x) {
    if (t == 0) {
      firstFrame(x);
    } else {
      forEachIndex(int(chunks), threads, [&](int c) { codeChunk(x, std::size_t(c)); });
      for (const ChunkStats& st : chunkOut) {
        maxErr = std::max(maxErr, st.maxErr);
        sumSq += st.sumSq;
        selectedNow += st.selected;
      }
    }
    selectedValues += std::size_t(selectedNow);
    ++t;
  }

  void finish(TrlStats& stats, std::optional<Box>& nonEmpty, std::optional<Box>& selected) {
    temporalBoxes(nonEmpty, selected);
    stats.voxels = nv;
    stats.selectedValues = selectedValues;
    stats.maxDecodeError = maxErr;
    stats.rmsDecodeError = std::sqrt(sumSq / (double(nv) * nf));
    groupChangesByVoxel(stats);
  }

  // Index-space boxes of the voxels non-empty, and selected, at some frame: the chunks' joined
  // (min and max commute: any thread count).
  void temporalBoxes(std::optional<Box>& nonEmpty, std::optional<Box>& selected) {
    BoxAccumulator nonEmptyBox, selectedBox;
    for (ChunkBoxes& b : boxes) {
      b.nonEmpty.flush();
      b.selected.flush();
      nonEmptyBox.join(b.nonEmpty.box);
      selectedBox.join(b.selected.box);
    }
    boxes = {};
    coded = {};
    nonEmpty = nonEmptyBox.box();
    selected = selectedBox.box();
  }

  std::pair<std::size_t, std::size_t> chunkVoxels(std::size_t c) const {
    return {c * kChunkVoxels, std::min(nv, (c + 1) * kChunkVoxels)};
  }

  // Per voxel of chunk c, its coded changes (a buffer of the calling thread's, counted again by
  // each pass that needs it rather than kept for the whole grid).
  const LargeVector<std::uint16_t>& countChanges(std::size_t c) const {
    LargeVector<std::uint16_t>& n = threadBuffers().counts;
    const auto range = chunkVoxels(c);
    const std::size_t v0 = range.first;
    n.assign(range.second - v0, 0);
    for (int f = 1; f < nf; ++f) changes[c * std::size_t(nf) + std::size_t(f)].voxels.forEach([&](std::uint32_t v) { ++n[v - v0]; });
    return n;
  }

  // The changes grouped by voxel, frames ascending, chunk by chunk on the threads: each chunk's
  // per-voxel counts, its words' bits, ranks and code starts from 0; then (prefix sums over the
  // chunks) each chunk's first rank and code, and per chunk its codes.
  void groupChangesByVoxel(TrlStats& stats) {
    const std::size_t words = (nv + 63) / 64;
    d.changing.assign(words, 0);
    d.rankBase.assign(words, 0);
    d.codeBase.assign(words + 1, 0);
    std::vector<std::size_t> chunkRank(chunks + 1, 0), chunkCode(chunks + 1, 0);
    forEachIndex(int(chunks), threads, [&](int ci) {
      const std::size_t c = std::size_t(ci);
      const auto range = chunkVoxels(c);  // plain variables: clang 14 cannot capture bindings
      const std::size_t v0 = range.first, v1 = range.second;
      const LargeVector<std::uint16_t>& n = countChanges(c);
      std::size_t changing = 0, codes = 0;
      for (std::size_t w = v0 / 64; w < (v1 + 63) / 64; ++w) {
        d.rankBase[w] = std::uint32_t(changing);
        d.codeBase[w] = std::uint32_t(codes);
        for (std::size_t v = w * 64; v < std::min(v1, w * 64 + 64); ++v)
          if (n[v - v0]) {
            d.changing[w] |= std::uint64_t(1) << (v & 63);
            ++changing;
            codes += std::size_t(n[v - v0]) + 1;
          }
      }
      chunkRank[c + 1] = changing;
      chunkCode[c + 1] = codes;
    });
    for (std::size_t c = 0; c < chunks; ++c) {
      chunkRank[c + 1] += chunkRank[c];
      chunkCode[c + 1] += chunkCode[c];
    }
    const std::size_t changingVoxels = chunkRank[chunks], codes = chunkCode[chunks];
    d.codeBase[words] = std::uint32_t(codes);
    const bool wide = nf > 255;
    d.cursor.resize(changingVoxels);  // every cursor is set below, at its voxel's first code
    d.codeValue.resize(codes);       // every code is set below
    d.codeNext.allocate(codes, wide);
    writeCodes(chunkRank, chunkCode);
    changes = {};
    changesPool.release();
    stats.changingVoxels = changingVoxels;
    stats.codes = (nv - changingVoxels) + codes;
  }

  // Per chunk on the threads: its words' ranks and code starts made global, then per voxel its
  // frame-0 code and one code per change (the last code never ends).
  void writeCodes(const std::vector<std::size_t>& chunkRank, const std::vector<std::size_t>& chunkCode) {
    forEachIndex(int(chunks), threads, [&](int ci) {
      const std::size_t c = std::size_t(ci);
      const auto range = chunkVoxels(c);  // plain variables: clang 14 cannot capture bindings
      const std::size_t v0 = range.first, v1 = range.second;
      for (std::size_t w = v0 / 64; w < (v1 + 63) / 64; ++w) {
        d.rankBase[w] += std::uint32_t(chunkRank[c]);
        d.codeBase[w] += std::uint32_t(chunkCode[c]);
      }
      d.codeNext.withData([&](auto* codeNext) {
        writeChunkCodes(c, chunkRank[c], chunkRank[c + 1], chunkCode[c], codeNext);
      });
    });
  }

  // writeCodes' codes of chunk c (its ranks [rank0, rank1), its first code), through local
  // pointers: a store of one byte may alias any array's bookkeeping, which the compiler would
  // otherwise load again at every code.
  template <class Next>
  void writeChunkCodes(std::size_t c, std::size_t rank0, std::size_t rank1, std::size_t code0, Next* codeNext) {
    const auto range = chunkVoxels(c);  // plain variables: clang 14 cannot capture bindings
    const std::size_t v0 = range.first, v1 = range.second;
    const std::uint16_t* n = countChanges(c).data();
    LargeVector<std::uint32_t>& fillBuffer = threadBuffers().fill;
    fillBuffer.resize(rank1 - rank0);
    std::uint32_t* fill = fillBuffer.data();  // per changing voxel: its next code (each set below)
    std::uint32_t* cursor = d.cursor.data() + rank0;
    T* codeValue = d.codeValue.data();
    const T* current = d.current.data();
    std::size_t code = code0, r = 0;
    for (std::size_t v = v0; v < v1; ++v)
      if (n[v - v0]) {
        cursor[r] = std::uint32_t(code);
        fill[r++] = std::uint32_t(code);
        codeValue[code] = current[v];
        code += std::size_t(n[v - v0]) + 1;
        codeNext[code - 1] = Next(nf);
      }
    for (int f = 1; f < nf; ++f) {
      const FrameChanges& frame = changes[c * std::size_t(nf) + std::size_t(f)];
      const T* values = frame.values.data();
      std::size_t e = 0;
      frame.voxels.forEach([&](std::uint32_t v) {
        std::uint32_t& at = fill[d.rank(v) - rank0];
        codeNext[at] = Next(f);
        codeValue[++at] = values[e++];
      });
    }
  }
};

}  // namespace

struct TrlEncoder::State {
  std::string name;
  GridLayout layout;
  int frames = 0;
  std::variant<Typed<std::uint8_t>, Typed<std::uint16_t>, Typed<float>> typed;
};

TrlEncoder::TrlEncoder(std::string name, const GridLayout& layout, int frames, const TransferFunction& tf,
                       double tolerance, const std::uint8_t* inside, int spanFrames, int threads, bool wholeGrid)
    : state_(std::make_unique<State>()) {
  if (frames < 1 || frames > Trl::kMaxFrames)
    throw std::invalid_argument("sequence '" + name + "': " + std::to_string(frames) +
                                " frames, the TRL takes 1 to " + std::to_string(Trl::kMaxFrames));
  if (layout.dims.count() >= std::size_t(UINT32_MAX))
    throw std::invalid_argument("sequence '" + name + "': too many voxels for the TRL");
  State& s = *state_;
  s.name = std::move(name);
  s.layout = layout;
  s.frames = frames;
  auto setUp = [&](auto& t) {
    t.dims = layout.dims;
    t.nf = frames;
    t.span = spanFrames;
    t.threads = threads;
    t.wholeGrid = wholeGrid;
    t.tf = tf;
    t.tolerance = tolerance;
    if (inside) t.inside.assign(inside, inside + layout.dims.count());
    t.init();
  };
  switch (layout.type) {
    case VoxelType::UInt8: s.typed.emplace<0>(); break;
    case VoxelType::UInt16: s.typed.emplace<1>(); break;
    case VoxelType::Float32: s.typed.emplace<2>(); break;
  }
  std::visit(setUp, s.typed);
}

TrlEncoder::~TrlEncoder() = default;
TrlEncoder::TrlEncoder(TrlEncoder&&) noexcept = default;
TrlEncoder& TrlEncoder::operator=(TrlEncoder&&) noexcept = default;

int TrlEncoder::framesAdded() const {
  return std::visit([](const auto& t) { return t.t; }, state_->typed);
}

void TrlEncoder::add(const void* voxels) {
  std::visit(
      [&](auto& t) {
        using T = typename std::decay_t<decltype(t.d.current)>::value_type;
        if (t.t >= t.nf)
          throw std::logic_error("sequence '" + state_->name + "': more than " + std::to_string(t.nf) + " frames");
        t.add(static_cast<const T*>(voxels));
      },
      state_->typed);
}

void TrlEncoder::add(const Volume& frame) {
  if (!(frame.dims() == state_->layout.dims) || frame.type() != state_->layout.type)
    throw std::invalid_argument("sequence '" + state_->name + "': frame " + std::to_string(framesAdded()) +
                                " does not match the first frame's grid");
  std::visit([&](const auto& s) { add(static_cast<const void*>(s.data())); }, frame.storage());
}

Trl TrlEncoder::finish() {
  if (framesAdded() != state_->frames)
    throw std::logic_error("sequence '" + state_->name + "': " + std::to_string(framesAdded()) + " of " +
                           std::to_string(state_->frames) + " frames encoded");
  Trl trl;
  trl.layout_ = state_->layout;
  trl.frames_ = state_->frames;
  std::visit(
      [&](auto& t) {
        t.finish(trl.stats_, trl.nonEmpty_, trl.selected_);
        trl.data_ = std::move(t.d);
      },
      state_->typed);
  state_.reset();
  return trl;
}

}  // namespace tvcast
