#include "render/coherent_renderer.h"

#include "core/seconds_since.h"
#include "render/plain_ray_pairs.h"
#include "render/tile_stats.h"

#include <algorithm>
#include <chrono>
#include <stdexcept>

namespace tvcast {

CoherentRenderer::CoherentRenderer(const Scene& scene, const Camera& camera, const RenderSettings& settings,
                                   ActivityCache* cache)
    : model_(scene, camera, settings), cache_(cache), settings_(settings) {
  if (settings.method != Method::CohSl1 && settings.method != Method::CohSl2 && settings.method != Method::CohSl3)
    throw std::invalid_argument("CoherentRenderer renders coh-sl1, coh-sl2 and coh-sl3 only");
}

void CoherentRenderer::preprocess() {
  model_.prepare(settings_.method == Method::CohSl3, cache_);
  const int w = model_.camera().width, h = model_.camera().height, n = model_.count();
  std::vector<std::vector<SampleRange>> sl2;  // per modality, per pixel
  if (settings_.method == Method::CohSl2 && model_.frames > 1)
    for (int m = 0; m < n; ++m) {
      const CoherentModality& mod = model_.modalities[std::size_t(m)];
      sl2.push_back(sl2Intervals(mod.view, mod.sampleBox, mod.trl->dims(), mod.activity->cells, settings_,
                                 [&mod](std::size_t c) { return mod.activity->everActive(c); }));
    }
  // Pixel (x, y)'s ranges into out[0..n); false when all are empty.
  auto rangesAt = [&](int x, int y, SampleRange* out) {
    if (sl2.empty()) return model_.sl1(model_.ray(x, y), out);
    bool any = false;
    const std::size_t p = std::size_t(y) * std::size_t(w) + std::size_t(x);
    for (int m = 0; m < n; ++m) {
      out[m] = sl2[std::size_t(m)][p];
      any = any || !out[m].empty();
    }
    return any;
  };
  footprint_ = Footprint{std::vector<int>(std::size_t(h), 0), std::vector<int>(std::size_t(h), 0),
                         std::vector<std::size_t>(std::size_t(h) + 1, 0)};
  constexpr int kRows = 8;  // rows per work item
  forEachTile(1, h, kRows, settings_.threads, [&](int, int y0, int, int y1) {
    SampleRange r[kMaxModalities];
    for (int y = y0; y < y1; ++y) {
      int x0 = 0, x1 = w;
      while (x0 < w && !rangesAt(x0, y, r)) ++x0;
      if (x0 == w) x0 = x1 = 0;
      else
        while (!rangesAt(x1 - 1, y, r)) --x1;
      footprint_.rowX0[std::size_t(y)] = x0;
      footprint_.rowX1[std::size_t(y)] = x1;
    }
  });
  for (int y = 0; y < h; ++y)
    footprint_.rowSlot[std::size_t(y) + 1] =
        footprint_.rowSlot[std::size_t(y)] + std::size_t(footprint_.rowX1[std::size_t(y)] - footprint_.rowX0[std::size_t(y)]);
  baseRanges_.assign(footprint_.slots() * std::size_t(n), {});
  forEachTile(1, h, kRows, settings_.threads, [&](int, int y0, int, int y1) {
    for (int y = y0; y < y1; ++y)
      for (int x = footprint_.rowX0[std::size_t(y)]; x < footprint_.rowX1[std::size_t(y)]; ++x)
        rangesAt(x, y, baseRanges_.data() + footprint_.slot(x, y) * std::size_t(n));
  });
}

namespace {

// No prediction at the last frame, nor for a while after a prediction that left nearly every ray
// due (incoherent data): the due rays are then cast as brute force casts them (the same samples,
// the same bits) and are due again at the next frame. The while doubles at each such probe.
class PlainCasts {
 public:
  explicit PlainCasts(int first) : plainUntil_(first - 1) {}
  // Whether frame t (of first..last) is cast without prediction; `next` is the T-Buffer's.
  bool at(int t, int last, const std::vector<std::uint16_t>& next) {
    if (predicted_) {
      std::int64_t due = 0;
      for (std::size_t p = 0; p < next.size(); ++p) due += next[p] == t ? 1 : 0;
      if (double(due) >= CoherentModel::kPlainShare * double(castBefore_)) {
        plainUntil_ = t + backoff_ - 1;
        backoff_ *= 2;
      } else {
        backoff_ = 1;
      }
    }
    return t == last || t <= plainUntil_;
  }
  void cast(bool plain, std::int64_t rays) {
    predicted_ = !plain;
    castBefore_ = rays;
  }

 private:
  bool predicted_ = false;     // the frame before was cast with prediction
  std::int64_t castBefore_ = 0;  // rays cast at the frame before
  int plainUntil_, backoff_ = 1;
};

}  // namespace

void CoherentRenderer::render(int first, int last, const FrameSink& sink) {
  if (!model_.prepared()) throw std::logic_error("CoherentRenderer::render before preprocess");
  const int w = model_.camera().width, h = model_.camera().height, n = model_.count();
  TBuffer tbuf(footprint_.slots(), n);
  tbuf.ranges = baseRanges_;
  std::fill(tbuf.next.begin(), tbuf.next.end(), std::uint16_t(first));
  std::fill(tbuf.resume.begin(), tbuf.resume.end(), RayResume::fromStart(model_.frames));
  Image image(w, h);
  TileStats tiles(w, h, settings_.tileSize);
  PlainCasts plainCasts(first);
  for (int t = first; t <= last; ++t) {
    const auto start = std::chrono::steady_clock::now();
    model_.seek(t);
    const double step = secondsSince(start);
    const bool plain = plainCasts.at(t, last, tbuf.next);
    castDueRays(t, plain, tbuf, image, tiles);
    FrameStats stats = tiles.sum();
    stats.frame = t;
    stats.stepSeconds = step;
    plainCasts.cast(plain, stats.raysCast);
    stats.tbufferBytes = std::int64_t(tbuf.bytes());
    stats.seconds = secondsSince(start);
    sink(t, image, stats);
  }
}

// The paper's frame step: every ray due at frame t is cast (with its prediction of the next frame
// its colour can change, unless `plain`), the others keep their colour.
void CoherentRenderer::castDueRays(int t, bool plain, TBuffer& tbuf, Image& image, TileStats& tiles) {
  const int w = model_.camera().width, n = model_.count(), frames = model_.frames;
  const bool refine = settings_.method == Method::CohSl3;
  const SceneSampler scene = model_.sampler(refine && !plain);
  beginCasts(std::size_t(w) * std::size_t(model_.camera().height));
  const bool pairs = plain && plainCasts(scene, settings_);
  tiles.run(settings_.threads, [&](int x0, int y0, int x1, int y1, FrameStats& ts) {
    SampleRange refined[kMaxModalities];
    SceneRay ray;
    // A plain cast's result; slot s of pixel p.
    const auto took = [&](std::pair<std::size_t, std::size_t> ps, const RayResult& r) {
      ++ts.raysCast;
      markCast(ps.first);
      ts.samples += r.samples;
      image.pixels[ps.first] = r.color;
      tbuf.next[ps.second] = std::uint16_t(t + 1);
      tbuf.resume[ps.second] = RayResume::fromStart(frames);
    };
    PlainRayPairs<std::pair<std::size_t, std::size_t>, decltype(took)> plainRays(scene, settings_, took);
    for (int y = y0; y < y1; ++y) {
      const int fx0 = std::clamp(footprint_.rowX0[std::size_t(y)], x0, x1);
      const int fx1 = std::clamp(footprint_.rowX1[std::size_t(y)], fx0, x1);
      ts.raysMissed += (fx0 - x0) + (x1 - fx1);  // outside the footprint: never cast
      const std::size_t rowPixel = std::size_t(y) * std::size_t(w), rowSlot = fx0 < fx1 ? footprint_.slot(fx0, y) : 0;
      for (int x = fx0; x < fx1; ++x) {
        const std::size_t p = rowPixel + std::size_t(x), s = rowSlot + std::size_t(x - fx0);
        const bool empty = tbuf.empty(s);
        if (tbuf.next[s] != t) {
          ++(empty ? ts.raysMissed : ts.raysUnchanged);
          continue;
        }
        if (empty) {  // SL3 may leave a due ray nothing to sample: it is transparent now
          image.pixels[p] = {};
          markCast(p);
          tbuf.next[s] = TBuffer::kNever;
          ++ts.raysMissed;
          continue;
        }
        SampleRange* ranges = tbuf.rangesOf(s);
        model_.setRay(x, y, ray);
        if (pairs) {
          plainRays.add({p, s}, ray.modality[0], ranges[0]);
          continue;
        }
        if (plain) {
          took({p, s}, castScene(scene, ray, ranges, settings_));
          continue;
        }
        const RayPrediction r = castScenePredict(scene, ray, ranges, settings_, t, tbuf.resume[s],
                                                 refine ? refined : nullptr);
        ++ts.raysCast;
        markCast(p);
        ts.samples += r.samples;
        image.pixels[p] = r.color;
        tbuf.next[s] = r.next >= frames ? TBuffer::kNever : std::uint16_t(r.next);
        if (refine) std::copy(refined, refined + n, ranges);
        tbuf.resume[s] = r.restart ? RayResume::fromStart(frames) : r.resume;
      }
    }
    plainRays.finish();
  });
}

}  // namespace tvcast
