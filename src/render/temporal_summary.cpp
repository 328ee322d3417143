#include "render/temporal_summary.h"

#include <algorithm>
#include <climits>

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

TemporalSummary TemporalSummary::scan(const Sequence& seq, double emptyThreshold, const Classifier* relevance) {
  TemporalSummary out;
  const Dims d = seq.dims();
  out.relevantCells = CellGrid(relevance ? d : Dims{1, 1, 1});
  glm::ivec3 lo(INT_MAX), hi(INT_MIN);
  std::vector<float> cmin, cmax;
  for (int f = 0; f < seq.frameCount(); ++f) {
    const Volume v = seq.frame(f);
    std::visit(
        [&](const auto& s) {
          std::size_t n = 0;
          for (int k = 0; k < d.z; ++k)
            for (int j = 0; j < d.y; ++j)
              for (int i = 0; i < d.x; ++i, ++n)
                if (!(double(s[n]) < emptyThreshold)) {
                  lo = glm::min(lo, glm::ivec3(i, j, k));
                  hi = glm::max(hi, glm::ivec3(i, j, k));
                }
        },
        v.storage());
    if (relevance) {
      cellRanges(v, cmin, cmax);
      auto& flag = out.relevantCells.flag;
      for (std::size_t c = 0; c < flag.size(); ++c)
        if (!flag[c] && relevance->mayContribute(cmin[c], cmax[c])) flag[c] = 1;
    }
  }
  if (lo.x <= hi.x) {
    const Box grid = gridBox(d);
    out.nonEmptyBox = sampleBoxAround(Box{glm::dvec3(lo), glm::dvec3(hi)}, grid.lo, grid.hi);
  }
  return out;
}

}  // namespace tvcast
