// The SIMD sampling kernel, compiled once per Highway target (foreach_target.h re-includes this
// file) and dispatched at run time.
#undef HWY_TARGET_INCLUDE
#define HWY_TARGET_INCLUDE "render/sample_kernel.cpp"
#include <hwy/foreach_target.h>  // must come before highway.h
#include <hwy/highway.h>

#include <algorithm>
#include <bit>
#include <climits>
#include <cstddef>
#include <cstdint>
#include <stdexcept>
#include <string>
#include <vector>

#include "render/sample_kernel.h"
#include "trl/cell_grid.h"

HWY_BEFORE_NAMESPACE();
namespace tvcast {
namespace HWY_NAMESPACE {
namespace hn = hwy::HWY_NAMESPACE;

using DF = hn::ScalableTag<float>;
using DI = hn::RebindToSigned<DF>;
using DU = hn::RebindToUnsigned<DF>;
using VF = hn::Vec<DF>;
using VI = hn::Vec<DI>;
using VU = hn::Vec<DU>;

// The AVX-512 targets, on which the kernel takes some instructions directly.
#define TVCAST_KERNEL_AVX512 (HWY_TARGET == HWY_AVX3 || HWY_TARGET == HWY_AVX3_DL)

// int(x) lane by lane for x in [0, INT_MAX]: the bare truncating conversion, without the four
// instructions with which Highway's ConvertTo saturates values beyond the int range.
HWY_INLINE VI truncateInRange(VF x) {
#if TVCAST_KERNEL_AVX512
  return VI{_mm512_cvttps_epi32(x.raw)};
#elif HWY_TARGET == HWY_AVX2
  return VI{_mm256_cvttps_epi32(x.raw)};
#elif HWY_TARGET == HWY_SSE4 || HWY_TARGET == HWY_SSSE3
  return VI{_mm_cvttps_epi32(x.raw)};
#else
  return hn::ConvertTo(DI(), x);
#endif
}

// x > 0 ? x : 0, then that < hi ? it : hi, lane by lane (core/clamp_to_range.h): x86's max and
// min take their second operand when the comparison is false (NaN included), one instruction each.
HWY_INLINE VF clampLanes(VF x, VF hi) {
#if TVCAST_KERNEL_AVX512
  return VF{_mm512_min_ps(_mm512_max_ps(x.raw, _mm512_setzero_ps()), hi.raw)};
#elif HWY_TARGET == HWY_AVX2
  return VF{_mm256_min_ps(_mm256_max_ps(x.raw, _mm256_setzero_ps()), hi.raw)};
#elif HWY_TARGET == HWY_SSE4 || HWY_TARGET == HWY_SSSE3
  return VF{_mm_min_ps(_mm_max_ps(x.raw, _mm_setzero_ps()), hi.raw)};
#else
  const VF zero = hn::Zero(DF());
  x = hn::IfThenElse(x > zero, x, zero);
  return hn::IfThenElse(x < hi, x, hi);
#endif
}

// One axis of locate(): the index-space coordinate x clamped to the voxel centres [0, hi], its
// cell origin i (0 <= i <= maxCell = max(n - 2, 0)) and the weight of the +1 voxel. A NaN x (which
// locate() never gets: positions are finite) is taken as 0, so the lanes stay inside the grid.
HWY_INLINE void locateAxis(VF x, VF hi, VI maxCell, VI& i, VF& w) {
  const DF df;
  x = clampLanes(x, hi);
  i = hn::Min(truncateInRange(x), maxCell);
  w = hn::Sub(x, hn::ConvertTo(df, i));
}

HWY_INLINE VF lerp(VF a, VF b, VF w) { return hn::Add(a, hn::Mul(w, hn::Sub(b, a))); }

// The grid being sampled: its voxels, its VoxelQuads words (8-bit grids; nullptr: none) and the
// linear strides of the +1 neighbours (0 along an axis of one voxel, as sampleWith has them).
struct Grid {
  const void* data;
  const std::uint32_t* quads;
  VoxelType type;
  std::int32_t nx, ny, voxels, sy, sz;
};

// The four voxels of VoxelQuads words q (bytes 0 to 3: o, o + 1, o + sy, o + sy + 1), as floats.
HWY_INLINE void quadAt(VU q, VF& v00, VF& v10, VF& v01, VF& v11) {
  const DF df;
  const DI di;
  const DU du;
  const VU byte = hn::Set(du, 0xFFu);
  v00 = hn::ConvertTo(df, hn::BitCast(di, hn::And(q, byte)));
  v10 = hn::ConvertTo(df, hn::BitCast(di, hn::And(hn::ShiftRight<8>(q), byte)));
  v01 = hn::ConvertTo(df, hn::BitCast(di, hn::And(hn::ShiftRight<16>(q), byte)));
  v11 = hn::ConvertTo(df, hn::BitCast(di, hn::ShiftRight<24>(q)));
}

// The voxels at linear offsets o and o + 1 (x neighbours, o + 1 < voxels), as floats.
HWY_INLINE void pairAt(const Grid& g, VI o, VF& v0, VF& v1) {
  const DF df;
  const DI di;
  const DU du;
  if (g.type == VoxelType::Float32) {
    const float* f = static_cast<const float*>(g.data);
    v0 = hn::GatherIndex(df, f, o);
    v1 = hn::GatherIndex(df, f, hn::Add(o, hn::Set(di, 1)));
    return;
  }
  const std::uint32_t* words = static_cast<const std::uint32_t*>(g.data);
  if (g.type == VoxelType::UInt16) {
    // 4 bytes at 2o hold voxels o and o + 1 (little endian); they end within the grid.
    const VU w = hn::GatherOffset(du, words, hn::Add(o, o));
    v0 = hn::ConvertTo(df, hn::BitCast(di, hn::And(w, hn::Set(du, 0xFFFFu))));
    v1 = hn::ConvertTo(df, hn::BitCast(di, hn::ShiftRight<16>(w)));
    return;
  }
  // UInt8: 4 bytes from o, moved back to end within the grid and shifted down by as much.
  const VI at = hn::Min(o, hn::Set(di, g.voxels - 4));
  const VU shift = hn::BitCast(du, hn::ShiftLeft<3>(hn::Sub(o, at)));
  const VU w = hn::GatherOffset(du, words, at) >> shift;
  v0 = hn::ConvertTo(df, hn::BitCast(di, hn::And(w, hn::Set(du, 0xFFu))));
  v1 = hn::ConvertTo(df, hn::BitCast(di, hn::And(hn::ShiftRight<8>(w), hn::Set(du, 0xFFu))));
}

// The voxel at linear offset o (o < voxels), as a float.
HWY_INLINE VF voxelAt(const Grid& g, VI o) {
  const DF df;
  const DI di;
  const DU du;
  if (g.type == VoxelType::Float32) return hn::GatherIndex(df, static_cast<const float*>(g.data), o);
  const std::uint32_t* words = static_cast<const std::uint32_t*>(g.data);
  const int bytes = g.type == VoxelType::UInt16 ? 2 : 1;
  const VI off = bytes == 2 ? hn::Add(o, o) : o;
  const VI at = hn::Min(off, hn::Set(di, g.voxels * bytes - 4));
  const VU w = hn::GatherOffset(du, words, at) >> hn::BitCast(du, hn::ShiftLeft<3>(hn::Sub(off, at)));
  return hn::ConvertTo(df, hn::BitCast(di, hn::And(w, hn::Set(du, bytes == 2 ? 0xFFFFu : 0xFFu))));
}

// locate() of index-space positions (x, y, z) in a grid of d voxels: the cells and weights.
struct Cells {
  VI i, j, k;
  VF wx, wy, wz;
};

// locate()'s bounds for a grid of d voxels as lanes: the last voxel centre and the last cell per
// axis (made once per batch, not per lane group: rebuilt in the loop, they cost a conversion and
// a broadcast each).
struct LocateLanes {
  VF hx, hy, hz;
  VI mx, my, mz;
  explicit LocateLanes(const Dims& d) {
    const DF df;
    const DI di;
    hx = hn::Set(df, float(d.x - 1)), hy = hn::Set(df, float(d.y - 1)), hz = hn::Set(df, float(d.z - 1));
    mx = hn::Set(di, d.x > 1 ? d.x - 2 : 0), my = hn::Set(di, d.y > 1 ? d.y - 2 : 0);
    mz = hn::Set(di, d.z > 1 ? d.z - 2 : 0);
  }
};

HWY_INLINE void locateCells(const LocateLanes& l, VF x, VF y, VF z, Cells& c) {
  locateAxis(x, l.hx, l.mx, c.i, c.wx);
  locateAxis(y, l.hy, l.my, c.j, c.wy);
  locateAxis(z, l.hz, l.mz, c.k, c.wz);
}

HWY_INLINE void locateCells(const Dims& d, VF x, VF y, VF z, Cells& c) { locateCells(LocateLanes(d), x, y, z, c); }

// Where the grid sampled lies: the whole grid located (in core), or, out of core, a block of a
// grid of `located` voxels whose first voxel is voxel `origin` of it. A located cell (i, j, k) is
// then the block's cell (i, j, k) - origin, clamped to the block's cells (those of in-block samples
// stay as they are: the clamp only keeps the lanes past a batch's count inside the block).
struct Placement {
  Dims located;
  glm::ivec3 origin{0};
  glm::ivec3 maxCell{0};  // the block's last cell, max(n - 2, 0) per axis
};

// A batch's grid constants as lanes: locate()'s bounds in the located grid, the linear strides.
struct GridLanes {
  LocateLanes locate;
  VI nx, ny, sy, sz;
  GridLanes(const Grid& g, const Placement& at) : locate(at.located) {
    const DI di;
    nx = hn::Set(di, g.nx), ny = hn::Set(di, g.ny), sy = hn::Set(di, g.sy), sz = hn::Set(di, g.sz);
  }
};

inline glm::ivec3 blockMaxCell(const Dims& d) {
  return {std::max(d.x - 2, 0), std::max(d.y - 2, 0), std::max(d.z - 2, 0)};
}

HWY_INLINE VI intoBlock(VI i, int origin, int maxCell) {
  const DI di;
  return hn::Min(hn::Max(hn::Sub(i, hn::Set(di, origin)), hn::Zero(di)), hn::Set(di, maxCell));
}

// locate() of index-space positions (x, y, z) into c (in a block: the block's cells).
template <bool InBlock>
HWY_INLINE void locateSamples(const GridLanes& gl, const Placement& at, VF x, VF y, VF z, Cells& c) {
  locateCells(gl.locate, x, y, z, c);
  if constexpr (InBlock) {
    c.i = intoBlock(c.i, at.origin.x, at.maxCell.x);
    c.j = intoBlock(c.j, at.origin.y, at.maxCell.y);
    c.k = intoBlock(c.k, at.origin.z, at.maxCell.z);
  }
}

// sampleWith in the cells c (locateSamples').
HWY_INLINE VF interpolateAt(const Grid& g, const GridLanes& gl, Interpolation interp, const Cells& c) {
  const DF df;
  const DI di;
  const VI &i = c.i, &j = c.j, &k = c.k;
  const VF &wx = c.wx, &wy = c.wy, &wz = c.wz;
  const VI base = hn::Add(hn::Mul(hn::Add(hn::Mul(k, gl.ny), j), gl.nx), i);
  const VI sy = gl.sy, sz = gl.sz;
  if (interp == Interpolation::Nearest) {
    const VF half = hn::Set(df, 0.5f);
    const VI zero = hn::Zero(di);
    VI o = hn::Add(base, hn::IfThenElse(hn::RebindMask(di, wx >= half), hn::Set(di, 1), zero));
    o = hn::Add(o, hn::IfThenElse(hn::RebindMask(di, wy >= half), sy, zero));
    o = hn::Add(o, hn::IfThenElse(hn::RebindMask(di, wz >= half), sz, zero));
    return voxelAt(g, o);
  }
  VF v000, v100, v010, v110, v001, v101, v011, v111;
  if (g.quads) {  // two gathers: the cell's lower and upper 2 x 2 voxels
    const DU du;
    quadAt(hn::GatherIndex(du, g.quads, base), v000, v100, v010, v110);
    quadAt(hn::GatherIndex(du, g.quads, hn::Add(base, sz)), v001, v101, v011, v111);
  } else {
    pairAt(g, base, v000, v100);
    pairAt(g, hn::Add(base, sy), v010, v110);
    pairAt(g, hn::Add(base, sz), v001, v101);
    pairAt(g, hn::Add(hn::Add(base, sy), sz), v011, v111);
  }
  const VF x00 = lerp(v000, v100, wx), x10 = lerp(v010, v110, wx);
  const VF x01 = lerp(v001, v101, wx), x11 = lerp(v011, v111, wx);
  const VF y0 = lerp(x00, x10, wy), y1 = lerp(x01, x11, wy);
  return lerp(y0, y1, wz);
}

// A mask's lanes as bits (bit l: lane l), lanes <= 32.
template <class D>
HWY_INLINE std::uint32_t laneBits(D d, hn::Mask<D> m) {
#if TVCAST_KERNEL_AVX512
  if constexpr (HWY_LANES(float) == 16 && sizeof(hn::TFromD<D>) == 4) {  // the mask register as it is
    (void)d;
    return std::uint32_t(_cvtmask16_u32(m.raw));
  }
#endif
  std::uint8_t bytes[8] = {};
  hn::StoreMaskBits(d, m, bytes);
  std::uint32_t bits = 0;
  for (int i = 0; i < int(hn::Lanes(d) + 7) / 8; ++i) bits |= std::uint32_t(bytes[i]) << (8 * i);
  return bits;
}

// Lanes s.. of a batch's cells and weights (SampleBatch, CellBatch).
template <class Batch>
HWY_INLINE void storeCells(const Cells& c, Batch& b, int s) {
  const DF df;
  const DI di;
  hn::Store(c.i, di, b.ci + s);
  hn::Store(c.j, di, b.cj + s);
  hn::Store(c.k, di, b.ck + s);
  hn::Store(c.wx, df, b.wx + s);
  hn::Store(c.wy, df, b.wy + s);
  hn::Store(c.wz, df, b.wz + s);
}

// The classifier table's entries i and i + 1 of each lane (0 <= i <= entries - 2), channel by
// channel: (r0, g0, b0, a0) entry i's, (r1, g1, b1, a1) entry i + 1's.
HWY_INLINE void tableEntries(const Classifier::Table& t, VI i, VF& r0, VF& g0, VF& b0, VF& a0, VF& r1, VF& g1,
                             VF& b1, VF& a1) {
#if TVCAST_KERNEL_AVX512
  // Without gathers: a lane's two entries are 8 consecutive floats, loaded as one row, and the 16
  // rows are transposed into the 8 channel vectors (the floats the gathers would give). Eight
  // 16-lane gathers cost more than the 16 loads and 24 shuffles: about 10 % of BF-SL1's time per
  // sample on this project's AMD Zen 5 machines (tvcast bench studies/fireball.json --methods bf-sl1).
  static_assert(HWY_LANES(float) == 16);
  alignas(64) std::uint32_t entry[16];  // 4 i: the first float of entry i
  _mm512_store_si512(entry, _mm512_slli_epi32(i.raw, 2));
  __m512 row[8];  // row l: lane l's 8 floats in its low half, lane l + 8's in its high half
  for (int l = 0; l < 8; ++l)
    row[l] = _mm512_insertf32x8(_mm512_castps256_ps512(_mm256_loadu_ps(t.rgba + entry[l])),
                                _mm256_loadu_ps(t.rgba + entry[l + 8]), 1);
  // An 8 x 8 transpose within each 256-bit half: unpack pairs of rows, then pairs of pairs ...
  const __m512 p0 = _mm512_unpacklo_ps(row[0], row[1]), p1 = _mm512_unpackhi_ps(row[0], row[1]);
  const __m512 p2 = _mm512_unpacklo_ps(row[2], row[3]), p3 = _mm512_unpackhi_ps(row[2], row[3]);
  const __m512 p4 = _mm512_unpacklo_ps(row[4], row[5]), p5 = _mm512_unpackhi_ps(row[4], row[5]);
  const __m512 p6 = _mm512_unpacklo_ps(row[6], row[7]), p7 = _mm512_unpackhi_ps(row[6], row[7]);
  constexpr int kLow = _MM_SHUFFLE(1, 0, 1, 0), kHigh = _MM_SHUFFLE(3, 2, 3, 2);
  const __m512 q0 = _mm512_shuffle_ps(p0, p2, kLow), q1 = _mm512_shuffle_ps(p0, p2, kHigh);
  const __m512 q2 = _mm512_shuffle_ps(p1, p3, kLow), q3 = _mm512_shuffle_ps(p1, p3, kHigh);
  const __m512 q4 = _mm512_shuffle_ps(p4, p6, kLow), q5 = _mm512_shuffle_ps(p4, p6, kHigh);
  const __m512 q6 = _mm512_shuffle_ps(p5, p7, kLow), q7 = _mm512_shuffle_ps(p5, p7, kHigh);
  // ... then the 128-bit quarters joined in lane order: q<c> (rows 0-3 of each half) and q<c + 4>
  // (rows 4-7) hold column c (entry i's channel c) in quarters 0 and 2, column c + 4 (entry
  // i + 1's) in quarters 1 and 3.
  const __m512i first = _mm512_set_epi32(27, 26, 25, 24, 11, 10, 9, 8, 19, 18, 17, 16, 3, 2, 1, 0);
  const __m512i second = _mm512_set_epi32(31, 30, 29, 28, 15, 14, 13, 12, 23, 22, 21, 20, 7, 6, 5, 4);
  r0 = VF{_mm512_permutex2var_ps(q0, first, q4)}, r1 = VF{_mm512_permutex2var_ps(q0, second, q4)};
  g0 = VF{_mm512_permutex2var_ps(q1, first, q5)}, g1 = VF{_mm512_permutex2var_ps(q1, second, q5)};
  b0 = VF{_mm512_permutex2var_ps(q2, first, q6)}, b1 = VF{_mm512_permutex2var_ps(q2, second, q6)};
  a0 = VF{_mm512_permutex2var_ps(q3, first, q7)}, a1 = VF{_mm512_permutex2var_ps(q3, second, q7)};
#else
  const DF df;
  const DI di;
  const VI p = hn::ShiftLeft<2>(i), q = hn::Add(p, hn::Set(di, 4));
  const VI one = hn::Set(di, 1), two = hn::Set(di, 2), three = hn::Set(di, 3);
  r0 = hn::GatherIndex(df, t.rgba, p), r1 = hn::GatherIndex(df, t.rgba, q);
  g0 = hn::GatherIndex(df, t.rgba, hn::Add(p, one)), g1 = hn::GatherIndex(df, t.rgba, hn::Add(q, one));
  b0 = hn::GatherIndex(df, t.rgba, hn::Add(p, two)), b1 = hn::GatherIndex(df, t.rgba, hn::Add(q, two));
  a0 = hn::GatherIndex(df, t.rgba, hn::Add(p, three)), a1 = hn::GatherIndex(df, t.rgba, hn::Add(q, three));
#endif
}

// Classifier::classify of values f: the table's colour, zero where f is empty or not selected.
HWY_INLINE void classify(const Classifier::Table& t, VF f, VF& r, VF& g, VF& b, VF& a) {
  const DF df;
  const DI di;
  auto pass = f >= hn::Set(df, t.threshold);
  if (t.selectionCount > 0) {
    auto selected = hn::FirstN(df, 0);
    for (int s = 0; s < t.selectionCount; ++s)
      selected = hn::Or(selected, hn::And(f >= hn::Set(df, t.selection[s].first), f <= hn::Set(df, t.selection[s].second)));
    pass = hn::And(pass, selected);
  }
  const VF zero = hn::Zero(df), maxU = hn::Set(df, t.maxU);
  if (hn::AllFalse(df, pass)) {  // nothing to look up
    r = g = b = a = zero;
    return;
  }
  // Lanes that do not pass (NaN among them) look up entry 0 and are zeroed below.
  VF u = hn::IfThenElseZero(pass, hn::Mul(hn::Sub(f, hn::Set(df, t.lo)), hn::Set(df, t.scale)));
  u = clampLanes(u, maxU);
  const VI i = hn::Min(truncateInRange(u), hn::Set(di, t.entries - 2));  // 0 <= u <= maxU: no saturation
  const VF w = hn::Sub(u, hn::ConvertTo(df, i));
  VF r0, g0, b0, a0, r1, g1, b1, a1;
  tableEntries(t, i, r0, g0, b0, a0, r1, g1, b1, a1);
  r = hn::IfThenElseZero(pass, lerp(r0, r1, w));
  g = hn::IfThenElseZero(pass, lerp(g0, g1, w));
  b = hn::IfThenElseZero(pass, lerp(b0, b1, w));
  a = hn::IfThenElseZero(pass, lerp(a0, a1, w));
}

// A ray's position terms as lanes (IndexRay::position: of + float(k) * df).
struct RayLanes {
  VF ox, oy, oz, dx, dy, dz;
  explicit RayLanes(const IndexRay& ray) {
    const DF df;
    ox = hn::Set(df, ray.of.x), oy = hn::Set(df, ray.of.y), oz = hn::Set(df, ray.of.z);
    dx = hn::Set(df, ray.df.x), dy = hn::Set(df, ray.df.y), dz = hn::Set(df, ray.df.z);
  }
};

// sampleBatchPair's zero test over VoxelQuads' brick maxima (sample_kernel.h).
struct ZeroTest {
  const std::uint32_t* maxima;  // 4 bytes read at a brick's byte offset, its maximum the lowest byte
  VI bricksX, bricksY;          // bricks per row, rows per plane
  VI above;                     // the classifier's zeroUpTo + 1: a maximum below it is zero
  ZeroTest(const std::uint8_t* brickMax, const Dims& voxels, const Classifier::Table& t)
      : maxima(reinterpret_cast<const std::uint32_t*>(brickMax)) {
    static_assert(kMaximaBrickCells == 4, "a cell's brick is its cell >> 2");
    const Dims n = maximaBricks(voxels);
    bricksX = hn::Set(DI(), n.x), bricksY = hn::Set(DI(), n.y);
    above = hn::Set(DI(), t.zeroUpTo + 1);
  }
  // Whether every lane's brick (of its cell in c) has its maximum at most the classifier's zeroUpTo.
  bool allZero(const Cells& c) const {
    const DI di;
    const DU du;
    const VI brick = hn::Add(hn::Mul(hn::Add(hn::Mul(hn::ShiftRight<2>(c.k), bricksY), hn::ShiftRight<2>(c.j)), bricksX),
                             hn::ShiftRight<2>(c.i));
    const VU m = hn::And(hn::GatherOffset(du, maxima, brick), hn::Set(du, 0xFFu));
    return hn::AllTrue(di, hn::BitCast(di, m) < above);
  }
};

// Lanes s.. of batch b (s < b.count; lane: Iota, made once: Highway builds an Iota through
// memory, and one per batch of lanes stalled on its stores, BF-SL1 about a quarter slower: tvcast
// bench studies/fireball.json); returns their bits of b.visible, at bit s on. With `zero`, lanes
// whose bricks' maxima are all at most the classifier's zeroUpTo are made zero colours without
// being valued (their values are not set).
template <bool InBlock>
HWY_INLINE std::uint32_t sampleLanes(const Grid& g, const GridLanes& gl, const Placement& at, Interpolation interp,
                                     const Classifier::Table& classifier, const RayLanes& r, VI lane, SampleBatch& b,
                                     int s, const ZeroTest* zero = nullptr) {
  const DF df;
  const DI di;
  const VI k = b.run >= 0 ? hn::Add(hn::Set(di, b.run + s), lane) : hn::Load(di, b.k + s);
  const VF kf = hn::ConvertTo(df, k);  // IndexRay::position: of + float(k) * df
  Cells c;
  locateSamples<InBlock>(gl, at, hn::Add(r.ox, hn::Mul(kf, r.dx)), hn::Add(r.oy, hn::Mul(kf, r.dy)),
                         hn::Add(r.oz, hn::Mul(kf, r.dz)), c);
  if (b.withCells) storeCells(c, b, s);
  if (zero && zero->allZero(c)) {
    const VF none = hn::Zero(df);
    hn::Store(none, df, b.r + s);
    hn::Store(none, df, b.g + s);
    hn::Store(none, df, b.b + s);
    hn::Store(none, df, b.a + s);
    return 0;
  }
  const VF v = interpolateAt(g, gl, interp, c);
  VF red, gr, bl, a;
  classify(classifier, v, red, gr, bl, a);
  hn::Store(v, df, b.value + s);
  hn::Store(red, df, b.r + s);
  hn::Store(gr, df, b.g + s);
  hn::Store(bl, df, b.b + s);
  hn::Store(a, df, b.a + s);
  return laneBits(df, a > hn::Zero(df)) << s;  // lanes past count: cleared by the caller
}

HWY_INLINE Grid gridOf(const void* data, const std::uint32_t* quads, VoxelType type, const Dims& d,
                       Interpolation interp) {
  const bool withQuads = quads && type == VoxelType::UInt8 && interp == Interpolation::Trilinear;
  return {data, withQuads ? quads : nullptr, type, d.x, d.y, std::int32_t(d.count()), d.y > 1 ? d.x : 0,
          d.z > 1 ? d.x * d.y : 0};
}

// Bits 0 .. count - 1 (0 <= count <= 32).
HWY_INLINE std::uint32_t countMask(int count) {
  return count >= 32 ? ~std::uint32_t(0) : (std::uint32_t(1) << count) - 1;
}

// Lanes past count repeat the last sample, or go on along a run: locate() keeps them inside the grid.
HWY_INLINE void padSamples(SampleBatch& b, int lanes) {
  if (b.run < 0)
    for (int i = b.count; i < SampleBatch::kCapacity && b.count > 0 && i % lanes != 0; ++i) b.k[i] = b.k[b.count - 1];
}

template <bool InBlock>
HWY_INLINE void sampleBatchAt(const void* data, const std::uint32_t* quads, VoxelType type, const Dims& d,
                              const Placement& at, Interpolation interp, const Classifier::Table& classifier,
                              const IndexRay& ray, SampleBatch& b) {
  const DI di;
  const int lanes = int(hn::Lanes(di));
  const Grid g = gridOf(data, quads, type, d, interp);
  padSamples(b, lanes);
  const RayLanes r(ray);
  const VI lane = hn::Iota(di, 0);
  std::uint32_t visible = 0;
  const GridLanes gl(g, at);
  for (int s = 0; s < b.count; s += lanes)
    visible |= sampleLanes<InBlock>(g, gl, at, interp, classifier, r, lane, b, s);
  b.visible = visible & countMask(b.count);
}

void SampleBatchT(const void* data, const std::uint32_t* quads, VoxelType type, const Dims& d, Interpolation interp,
                  const Classifier::Table& classifier, const IndexRay& ray, SampleBatch& b) {
  sampleBatchAt<false>(data, quads, type, d, Placement{d}, interp, classifier, ray, b);
}

void SampleBatchPairT(const void* data, const std::uint32_t* quads, const std::uint8_t* brickMax, VoxelType type,
                      const Dims& d, Interpolation interp, const Classifier::Table& classifier, const IndexRay& ray0,
                      SampleBatch& b0, const IndexRay& ray1, SampleBatch& b1) {
  const DI di;
  const int lanes = int(hn::Lanes(di));
  const Grid g = gridOf(data, quads, type, d, interp);
  const Placement at{d};
  padSamples(b0, lanes);
  padSamples(b1, lanes);
  const RayLanes r0(ray0), r1(ray1);
  const GridLanes gl(g, at);
  const VI lane = hn::Iota(di, 0);
  std::uint32_t visible0 = 0, visible1 = 0;
  const ZeroTest test(brickMax, d, classifier);
  // The maxima are the quads' voxels'; with no value zero (zeroUpTo -1) no group can be.
  const ZeroTest* zero = g.quads && brickMax && classifier.zeroUpTo >= 0 ? &test : nullptr;
  for (int s = 0; s < std::max(b0.count, b1.count); s += lanes) {
    if (s < b0.count) visible0 |= sampleLanes<false>(g, gl, at, interp, classifier, r0, lane, b0, s, zero);
    if (s < b1.count) visible1 |= sampleLanes<false>(g, gl, at, interp, classifier, r1, lane, b1, s, zero);
  }
  b0.visible = visible0 & countMask(b0.count);
  b1.visible = visible1 & countMask(b1.count);
}

void SampleBlockBatchT(const void* data, VoxelType type, const Dims& d, const Dims& grid, const glm::ivec3& origin,
                       Interpolation interp, const Classifier::Table& classifier, const IndexRay& ray, SampleBatch& b) {
  sampleBatchAt<true>(data, nullptr, type, d, Placement{grid, origin, blockMaxCell(d)}, interp, classifier, ray, b);
}

template <bool InBlock>
HWY_INLINE void cellBatchAt(const Dims& d, const Placement& at, const std::uint64_t* bits, const IndexRay& ray, int k0,
                            int count, CellBatch& b) {
  const DF df;
  const DI di;
  const DU du;
  const int lanes = int(hn::Lanes(df));
  const std::int32_t cx = d.x > 1 ? d.x - 1 : 1, cy = d.y > 1 ? d.y - 1 : 1;  // CellGrid::cellDims
  const std::uint32_t* words = reinterpret_cast<const std::uint32_t*>(bits);  // bit c: word c / 32, bit c % 32
  const VI lane = hn::Iota(di, 0);  // made once, as in SampleBatchT
  const VF ox = hn::Set(df, ray.of.x), oy = hn::Set(df, ray.of.y), oz = hn::Set(df, ray.of.z);
  const VF dx = hn::Set(df, ray.df.x), dy = hn::Set(df, ray.df.y), dz = hn::Set(df, ray.df.z);
  b.set = 0;
  for (int s = 0; s < count; s += lanes) {
    const VF kf = hn::ConvertTo(df, hn::Add(hn::Set(di, k0 + s), lane));  // IndexRay::position: of + float(k) * df
    Cells c;
    locateCells(at.located, hn::Add(ox, hn::Mul(kf, dx)), hn::Add(oy, hn::Mul(kf, dy)), hn::Add(oz, hn::Mul(kf, dz)),
                c);
    if constexpr (InBlock) {
      c.i = intoBlock(c.i, at.origin.x, at.maxCell.x);
      c.j = intoBlock(c.j, at.origin.y, at.maxCell.y);
      c.k = intoBlock(c.k, at.origin.z, at.maxCell.z);
    }
    const VI cell = hn::Add(hn::Mul(hn::Add(hn::Mul(c.k, hn::Set(di, cy)), c.j), hn::Set(di, cx)), c.i);
    const VU word = hn::GatherIndex(du, words, hn::ShiftRight<5>(cell));
    const VU bit = hn::And(word >> hn::BitCast(du, hn::And(cell, hn::Set(di, 31))), hn::Set(du, 1u));
    storeCells(c, b, s);
    hn::Store(cell, di, b.cell + s);
    b.set |= laneBits(du, hn::Ne(bit, hn::Zero(du))) << s;
  }
  if (count < CellBatch::kCapacity) b.set &= (std::uint32_t(1) << count) - 1;
}

void CellBatchT(const Dims& d, const std::uint64_t* bits, const IndexRay& ray, int k0, int count, CellBatch& b) {
  cellBatchAt<false>(d, Placement{d}, bits, ray, k0, count, b);
}

void CellBlockBatchT(const Dims& d, const Dims& grid, const glm::ivec3& origin, const std::uint64_t* bits,
                     const IndexRay& ray, int k0, int count, CellBatch& b) {
  cellBatchAt<true>(d, Placement{grid, origin, blockMaxCell(d)}, bits, ray, k0, count, b);
}

const char* KernelTargetT() { return hwy::TargetName(HWY_TARGET); }

}  // namespace HWY_NAMESPACE
}  // namespace tvcast
HWY_AFTER_NAMESPACE();

#if HWY_ONCE
namespace tvcast {

HWY_EXPORT(SampleBatchT);
HWY_EXPORT(SampleBatchPairT);
HWY_EXPORT(SampleBlockBatchT);
HWY_EXPORT(CellBatchT);
HWY_EXPORT(CellBlockBatchT);
HWY_EXPORT(KernelTargetT);

static_assert(std::endian::native == std::endian::little, "the kernel reads pairs of voxels as little-endian words");
static_assert(sizeof(Rgba) == 4 * sizeof(float), "the classifier's table is read as floats");

bool batchSamplable(const Dims& d) {
  return d.x >= 2 && d.count() >= 4 && d.count() <= std::size_t(INT_MAX / 4);
}

void sampleBatch(const void* data, const std::uint32_t* quads, VoxelType type, const Dims& d, Interpolation interp,
                 const Classifier::Table& classifier, const IndexRay& ray, SampleBatch& b) {
  HWY_DYNAMIC_DISPATCH(SampleBatchT)(data, quads, type, d, interp, classifier, ray, b);
}

void sampleBatchPair(const void* data, const std::uint32_t* quads, const std::uint8_t* brickMax, VoxelType type,
                     const Dims& d, Interpolation interp, const Classifier::Table& classifier, const IndexRay& ray0,
                     SampleBatch& b0, const IndexRay& ray1, SampleBatch& b1) {
  HWY_DYNAMIC_DISPATCH(SampleBatchPairT)(data, quads, brickMax, type, d, interp, classifier, ray0, b0, ray1, b1);
}

void sampleBlockBatch(const void* data, VoxelType type, const Dims& d, const Dims& grid, const glm::ivec3& origin,
                      Interpolation interp, const Classifier::Table& classifier, const IndexRay& ray, SampleBatch& b) {
  HWY_DYNAMIC_DISPATCH(SampleBlockBatchT)(data, type, d, grid, origin, interp, classifier, ray, b);
}

void cellBatch(const Dims& voxels, const std::uint64_t* bits, const IndexRay& ray, int k0, int count, CellBatch& b) {
  const Dims cells = CellGrid::cellDims(voxels);
  if (cells.count() <= std::size_t(INT_MAX) && k0 <= INT_MAX - CellBatch::kCapacity) {
    HWY_DYNAMIC_DISPATCH(CellBatchT)(voxels, bits, ray, k0, count, b);
    return;
  }
  b.set = 0;  // cells beyond 31 bits (or samples near INT_MAX): one by one
  for (int i = 0; i < count; ++i) {
    const CellPosition c = locate(voxels, ray.position(k0 + i));
    const std::size_t cell = cellIndex(cells, c);
    b.ci[i] = c.i, b.cj[i] = c.j, b.ck[i] = c.k, b.wx[i] = c.wx, b.wy[i] = c.wy, b.wz[i] = c.wz;
    b.cell[i] = cell <= std::size_t(INT_MAX) ? std::int32_t(cell) : -1;
    if ((bits[cell >> 6] >> (cell & 63)) & 1u) b.set |= std::uint32_t(1) << i;
  }
}

void cellBlockBatch(const Dims& d, const Dims& grid, const glm::ivec3& origin, const std::uint64_t* bits,
                    const IndexRay& ray, int k0, int count, CellBatch& b) {
  HWY_DYNAMIC_DISPATCH(CellBlockBatchT)(d, grid, origin, bits, ray, k0, count, b);
}

const char* sampleKernelTarget() { return HWY_DYNAMIC_DISPATCH(KernelTargetT)(); }

std::vector<std::string> sampleKernelTargets() {
  hwy::DisableTargets(0);  // list what the CPU has, whatever is in use
  std::vector<std::string> names;
  for (const std::int64_t t : hwy::SupportedAndGeneratedTargets()) names.push_back(hwy::TargetName(t));
  return names;  // Highway lists the best (lowest bit) first
}

void useSampleKernelTarget(const std::string& name) {
  hwy::DisableTargets(0);
  if (name.empty() || name == "best") return;
  std::int64_t keep = 0;
  for (const std::int64_t t : hwy::SupportedAndGeneratedTargets())
    if (name == hwy::TargetName(t)) keep = t;
  if (!keep) {
    std::string known;
    for (const std::string& n : sampleKernelTargets()) known += (known.empty() ? "" : ", ") + n;
    throw std::invalid_argument("SIMD target '" + name + "' is not one this CPU runs (" + known + ")");
  }
  hwy::DisableTargets(~keep);
}

}  // namespace tvcast
#endif
