#include "render/temporal_summary.h"

#include <algorithm>
#include <climits>
#include <cmath>
#include <limits>

#include "core/parallel.h"
#include "core/sequence_reader.h"

#include "render/index_ray.h"

namespace tvcast {

void cellRanges(const Volume& vol, std::vector<float>& cmin, std::vector<float>& cmax) {
  const Dims d = vol.dims();
  const Dims c = CellGrid::cellDims(d);
  std::vector<float> v(d.count());
  std::visit([&v](const auto& s) { std::copy(s.begin(), s.end(), v.begin()); }, vol.storage());
  // Separable: along x, then y, then z, each a min/max of two neighbours.
  std::vector<float> ax((std::size_t)c.x * d.y * d.z), bx(ax.size());
  for (int k = 0; k < d.z; ++k)
    for (int j = 0; j < d.y; ++j)
      for (int i = 0; i < c.x; ++i) {
        const float a = v[d.linear(i, j, k)], b = v[d.linear(std::min(i + 1, d.x - 1), j, k)];
        const std::size_t o = (std::size_t(k) * d.y + j) * c.x + i;
        ax[o] = std::min(a, b);
        bx[o] = std::max(a, b);
      }
  std::vector<float> ay((std::size_t)c.x * c.y * d.z), by(ay.size());
  for (int k = 0; k < d.z; ++k)
    for (int j = 0; j < c.y; ++j) {
      const int j1 = std::min(j + 1, d.y - 1);
      for (int i = 0; i < c.x; ++i) {
        const std::size_t s0 = (std::size_t(k) * d.y + j) * c.x + i, s1 = (std::size_t(k) * d.y + j1) * c.x + i;
        const std::size_t o = (std::size_t(k) * c.y + j) * c.x + i;
        ay[o] = std::min(ax[s0], ax[s1]);
        by[o] = std::max(bx[s0], bx[s1]);
      }
    }
  cmin.resize(c.count());
  cmax.resize(c.count());
  for (int k = 0; k < c.z; ++k) {
    const int k1 = std::min(k + 1, d.z - 1);
    for (int j = 0; j < c.y; ++j)
      for (int i = 0; i < c.x; ++i) {
        const std::size_t s0 = (std::size_t(k) * c.y + j) * c.x + i, s1 = (std::size_t(k1) * c.y + j) * c.x + i;
        const std::size_t o = c.linear(i, j, k);
        cmin[o] = std::min(ay[s0], ay[s1]);
        cmax[o] = std::max(by[s0], by[s1]);
      }
  }
}

namespace {

// Whether one of the n voxels of a row is non-empty (its value not below the threshold, as
// `double(x) < threshold` decides), in a form the compiler vectorizes: integers by their maximum
// against the least integer not below the threshold; floats by an OR of the lanes' tests.
template <class T>
bool anyNonEmpty(const T* row, int n, double threshold) {
  if constexpr (std::is_integral_v<T>) {
    if (!(threshold > 0)) return n > 0;  // every value is non-empty
    if (threshold > double(std::numeric_limits<T>::max())) return false;
    const T least = T(std::ceil(threshold));
    T most = 0;
    for (int i = 0; i < n; ++i) most = std::max(most, row[i]);
    return most >= least;
  } else {
    unsigned any = 0;
    for (int i = 0; i < n; ++i) any |= double(row[i]) < threshold ? 0u : 1u;
    return any != 0;
  }
}

// Frame f's part of the scan, by cell planes on the threads: the box of its non-empty voxels
// (per plane, joined in plane order) and the cells that may contribute set in `flag` (cells
// already set are not looked at again; OR commutes, so any thread count gives the same grid).
template <class T>
void scanFrame(const T* v, const Dims& d, double emptyThreshold, const Classifier* relevance, int threads,
               glm::ivec3& lo, glm::ivec3& hi, LargeVector<std::uint8_t>* flag) {
  std::vector<glm::ivec3> plo(std::size_t(d.z), glm::ivec3(INT_MAX)), phi(std::size_t(d.z), glm::ivec3(INT_MIN));
  const std::size_t plane = std::size_t(d.x) * std::size_t(d.y);
  forEachIndex(d.z, threads, [&](int k) {
    const T* row = v + std::size_t(k) * plane;
    for (int j = 0; j < d.y; ++j, row += d.x) {
      if (!anyNonEmpty(row, d.x, emptyThreshold)) continue;  // most rows of a sparse grid
      int a = 0, b = d.x - 1;
      while (double(row[a]) < emptyThreshold) ++a;
      while (double(row[b]) < emptyThreshold) --b;
      plo[std::size_t(k)] = glm::min(plo[std::size_t(k)], glm::ivec3(a, j, k));
      phi[std::size_t(k)] = glm::max(phi[std::size_t(k)], glm::ivec3(b, j, k));
    }
  });
  glm::ivec3 flo(INT_MAX), fhi(INT_MIN);  // this frame's non-empty voxels
  for (int k = 0; k < d.z; ++k) flo = glm::min(flo, plo[std::size_t(k)]), fhi = glm::max(fhi, phi[std::size_t(k)]);
  lo = glm::min(lo, flo), hi = glm::max(hi, fhi);
  if (!relevance || flo.x > fhi.x) return;
  const Dims c = CellGrid::cellDims(d);
  // Only cells with a non-empty corner may contribute (docs/exactness.md §6, the rule the cell
  // activity's box follows too); of those, a cell whose corners are all below the classifier's
  // threshold beyond mayContribute's widening cannot: the quick test before the full one.
  const glm::ivec3 cmax(c.x - 1, c.y - 1, c.z - 1);
  const glm::ivec3 clo = glm::clamp(flo - 1, glm::ivec3(0), cmax), chi = glm::clamp(fhi, glm::ivec3(0), cmax);
  const float threshold = relevance->threshold();
  forEachIndex(chi.z - clo.z + 1, threads, [&](int dk) {
    const int k = clo.z + dk;
    std::vector<T> lo(std::size_t(chi.x - clo.x + 1)), hi(lo.size());
    for (int j = clo.y; j <= chi.y; ++j) {
      CellGrid::rowRanges(v, d, j, k, clo.x, chi.x, lo.data(), hi.data());
      const std::size_t row = c.linear(clo.x, j, k);
      for (std::size_t m = 0; m < lo.size(); ++m) {
        if ((*flag)[row + m]) continue;
        const float a = float(lo[m]), b = float(hi[m]);
        if (b + 1e-5f * (std::abs(a) + std::abs(b) + 1.0f) < threshold) continue;
        if (relevance->mayContribute(a, b)) (*flag)[row + m] = 1;
      }
    }
  });
}

}  // namespace

TemporalSummary TemporalSummary::scan(const Sequence& seq, double emptyThreshold, const Classifier* relevance,
                                      int threads) {
  TemporalSummary out;
  const Dims d = seq.dims();
  out.relevantCells = CellGrid(relevance ? d : Dims{1, 1, 1});
  glm::ivec3 lo(INT_MAX), hi(INT_MIN);
  SequenceReader reader(seq);  // frames not held in memory are read by it, one after the other
  for (int f = 0; f < seq.frameCount(); ++f) {
    std::shared_ptr<const Volume> held;
    if (seq.holdsFrames()) held = seq.sharedFrame(f);
    const Volume& v = held ? *held : reader.read(f);
    std::visit([&](const auto& s) { scanFrame(s.data(), d, emptyThreshold, relevance, threads, lo, hi, &out.relevantCells.flag); },
               v.storage());
  }
  if (lo.x <= hi.x) {
    const Box grid = gridBox(d);
    out.nonEmptyBox = sampleBoxAround(Box{glm::dvec3(lo), glm::dvec3(hi)}, grid.lo, grid.hi);
  }
  return out;
}

TemporalSummary TemporalSummary::ofTrl(const Trl& trl) {
  TemporalSummary out;
  out.relevantCells = CellGrid(Dims{1, 1, 1});
  if (const std::optional<Box>& voxels = trl.nonEmptyVoxels()) {
    const Box grid = gridBox(trl.dims());
    out.nonEmptyBox = sampleBoxAround(*voxels, grid.lo, grid.hi);
  }
  return out;
}

}  // namespace tvcast
