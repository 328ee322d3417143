#include "render/simul_renderer.h"

#include <chrono>
#include <stdexcept>

#include <algorithm>
#include <climits>

#include "core/seconds_since.h"
#include "render/caster.h"
#include "render/compositing.h"
#include "render/modality_visit.h"
#include "render/plain_ray_pairs.h"
#include "render/ray_intervals.h"
#include "render/tile_stats.h"

namespace tvcast {

SimulRenderer::SimulRenderer(const Scene& scene, const Camera& camera, const RenderSettings& settings,
                             ActivityCache* cache)
    : model_(scene, camera, settings), cache_(cache), settings_(settings) {
  if (settings.method != Method::Simul) throw std::invalid_argument("SimulRenderer renders simul only");
}

void SimulRenderer::preprocess() { model_.prepare(true, cache_); }

namespace {

// A span of frames [frame, last] of one ray, resuming at sample k with colour acc.
struct Continuation {
  std::uint32_t pixel;
  std::int32_t k;
  std::int32_t frame, last;
  Rgba acc;
};

struct SpanResult {
  Rgba color;
  int samples;
};

// A sample of a span's batch: its modalities' cells and batch entries, and the end of the
// continuations it split off (in `later`). Trivial, as the casters' Visit: every member read is
// written by the visit.
struct SpanVisit {
  int k;
  ModalityMask active;
  int slot[kMaxModalities];
  CellPosition cp[kMaxModalities];
  std::size_t laterEnd;
};

// Visits samples k.. of interval iv at frame a, up to kBatchSamples with some modality active:
// their cells into `visits` and the batches, and the later spans they split off into `later`
// (colours to fill in), lowering `last`. Returns the next sample to visit.
template <class T0>
int visitSpanSamples(const SceneSampler& scene, const SceneRay& ray, const RayInterval& iv, int k, int a, int& last,
                     std::uint32_t pixel, std::vector<int>& events, std::vector<Continuation>& later,
                     SpanVisit* visits, int& count, SampleBatch* b) {
  const int n = kSingle<T0> ? 1 : scene.count;
  count = 0;
  for (int m = 0; m < n; ++m) b[m].count = 0;
  IntervalCells<kSlots<T0>> cells(scene, ray, iv, n);
  while (k <= iv.samples.k1 && count < kBatchSamples) {
    const int i = cells.at(k);
    if (!cells.anyLive(i)) {  // exactly zero at every frame of the span
      k = cells.pastZeros(k, i, a);
      continue;
    }
    SpanVisit& v = visits[count];
    v.active = 0;
    for (int m = 0; m < n; ++m) {
      if (!((iv.modalities >> m) & 1u) || !cells.live(m, i)) continue;
      const ModalitySampler& ms = scene.modality[m];
      const std::ptrdiff_t cell = liveCell(ms, ray.modality[m], cells.cells(m), i, k);
      if (cell < 0) continue;  // exactly zero at every frame of the span
      if (ms.shader) v.cp[m] = cells.cells(m).position(i);  // read by the shader only
      v.active |= ModalityMask(1u << m);
      v.slot[m] = b[m].count;
      b[m].k[b[m].count++] = k;
      // Once the span is down to frame a alone, no change (all after a) can split it: the state is
      // not read, so the samples after the last split cost no load of it.
      if (last > a && ms.activity->nextOf(std::size_t(cell), ms.activity->stateOf(std::size_t(cell))) <= last)
        ms.activity->relevantChangesIn(std::size_t(cell), a, last, events);
    }
    if (!v.active) {  // cut by the regions
      ++k;
      continue;
    }
    if (!events.empty()) {
      std::sort(events.begin(), events.end());
      events.erase(std::unique(events.begin(), events.end()), events.end());
      for (std::size_t e = events.size(); e-- > 0;) {
        later.push_back(Continuation{pixel, k, events[e], last, {}});
        last = events[e] - 1;
      }
      events.clear();
    }
    v.k = k++;
    v.laterEnd = later.size();
    ++count;
  }
  return k;
}

// Runs one span at its frame (every TRL's and activity's cursor frame), pushing the later spans it
// splits off: each resumes at its sample with the colour composited before it.
template <class T0>
SpanResult runSpan(const SceneSampler& scene, const SceneRay& ray, const SampleRange* ranges, Continuation c,
                   const RenderSettings& settings, std::vector<int>& events, std::vector<Continuation>& later) {
  const int a = c.frame, n = kSingle<T0> ? 1 : scene.count;
  Rgba acc = c.acc;
  int last = c.last, samples = 0;
  SpanVisit visits[kBatchSamples];
  SampleBatch b[kSlots<T0>];
  RayIntervals intervals(ranges, n, settings.step_mm, c.k);
  while (const auto iv = intervals.next()) {
    for (int k = iv->samples.k0; k <= iv->samples.k1;) {
      std::size_t pending = later.size();  // the batch's continuations start here
      int count = 0;
      k = visitSpanSamples<T0>(scene, ray, *iv, k, a, last, c.pixel, events, later, visits, count, b);
      for (int m = 0; m < n; ++m)
        if (b[m].count) fillBatch(scene.modality[m], ray.modality[m], settings.interpolation, b[m]);
      for (int i = 0; i < count; ++i) {
        const SpanVisit& v = visits[i];
        for (; pending < v.laterEnd; ++pending) later[pending].acc = acc;
        if (takeBatchPoint<T0>(scene, b, v.slot, v.cp, v.active, settings, acc, samples)) {
          later.resize(v.laterEnd);  // the samples visited past termination split nothing off
          return {acc, samples};
        }
      }
    }
  }
  return {finishRay(scene, acc, settings.compositing), samples};
}

// Work items of a frame: image tiles at the first frame (every ray starts there), chunks of
// kChunk continuations of the frame's queue after it.
constexpr int kChunk = 256;

int workItems(bool firstFrame, int w, int h, int tile, std::size_t queued) {
  if (firstFrame) return ((w + tile - 1) / tile) * ((h + tile - 1) / tile);
  return (int(queued) + kChunk - 1) / kChunk;
}

// What one task of forEachWorkItem reuses from ray to ray: runSpan's events, and the ray (its
// modalities set per continuation; not zeroed again for every one).
struct RunScratch {
  std::vector<int> events;
  SceneRay ray;
};

// run(continuation, item, scratch) for every continuation of the frame's work items, on the
// threads: at the first frame every pixel's ray from its start (frames first..last), after it
// the queue's continuations.
template <class Run>
void forEachWorkItem(bool firstFrame, int w, int h, int tile, int threads, int first, int last,
                     const std::vector<Continuation>& queue, int items, const Run& run) {
  if (firstFrame) {
    const int tilesX = (w + tile - 1) / tile;
    forEachTile(w, h, tile, threads, [&](int x0, int y0, int x1, int y1) {
      RunScratch scratch;
      const int item = (y0 / tile) * tilesX + x0 / tile;
      for (int y = y0; y < y1; ++y)
        for (int x = x0; x < x1; ++x) run(Continuation{std::uint32_t(y * w + x), INT32_MIN, first, last, {}}, item, scratch);
    });
    return;
  }
  forEachTile(items, 1, 1, threads, [&](int c0, int, int c1, int) {
    RunScratch scratch;
    for (int c = c0; c < c1; ++c)
      for (int i = c * kChunk; i < std::min(int(queue.size()), (c + 1) * kChunk); ++i) run(queue[std::size_t(i)], c, scratch);
  });
}

}  // namespace

void SimulRenderer::renderPlain(int first, int last, const FrameSink& sink) {
  const int w = model_.camera().width, h = model_.camera().height, tile = settings_.tileSize;
  TileStats tiles(w, h, tile);
  for (int a = first; a <= last; ++a) {
    const auto start = std::chrono::steady_clock::now();
    model_.seek(a);
    const double step = secondsSince(start);
    const SceneSampler scene = model_.sampler(false);
    beginCasts(std::size_t(w) * std::size_t(h));
    Image image(w, h);
    const bool pairs = plainCasts(scene, settings_);
    tiles.run(settings_.threads, [&](int x0, int y0, int x1, int y1, FrameStats& ts) {
      SceneRay ray;
      const auto took = [&](std::size_t p, const RayResult& r) {
        markCast(p);
        ++ts.raysCast;
        ts.samples += r.samples;
        image.pixels[p] = r.color;
      };
      PlainRayPairs<std::size_t, decltype(took)> plainRays(scene, settings_, took);
      for (int y = y0; y < y1; ++y)
        for (int x = x0; x < x1; ++x) {
          model_.setRay(x, y, ray);
          SampleRange ranges[kMaxModalities];
          if (!model_.sl1(ray, ranges)) {
            ++ts.raysMissed;
            continue;
          }
          const std::size_t p = std::size_t(y) * std::size_t(w) + std::size_t(x);
          if (pairs) plainRays.add(p, ray.modality[0], ranges[0]);
          else took(p, castScene(scene, ray, ranges, settings_));
        }
      plainRays.finish();
    });
    FrameStats fs = tiles.sum();
    fs.frame = a;
    fs.stepSeconds = step;
    fs.seconds = secondsSince(start);
    sink(a, image, fs);
  }
}

void SimulRenderer::render(int first, int last, const FrameSink& sink) {
  if (!model_.prepared()) throw std::logic_error("SimulRenderer::render before preprocess");
  if (model_.frames == 1) {  // one frame: nothing to predict
    renderPlain(first, last, sink);
    return;
  }
  const int w = model_.camera().width, h = model_.camera().height, tile = settings_.tileSize;
  const int nf = last - first + 1;
  // Frame a's image is final once frame a's spans have run: every span covering a starts at or
  // before a. Each span writes its first frame; later frames start as the frame before.
  Image image(w, h);
  FrameStats firstStats;
  std::vector<std::vector<Continuation>> pending(static_cast<std::size_t>(nf));  // by frame - first
  std::vector<Continuation> queue;
  for (int a = first; a <= last; ++a) {
    const auto start = std::chrono::steady_clock::now();
    FrameStats fs;
    fs.frame = a;
    model_.seek(a);
    fs.stepSeconds = secondsSince(start);
    const SceneSampler scene = model_.sampler(true);
    beginCasts(std::size_t(w) * std::size_t(h));
    queue.swap(pending[std::size_t(a - first)]);
    pending[std::size_t(a - first)].clear();
    const int items = workItems(a == first, w, h, tile, queue.size());
    std::vector<std::vector<Continuation>> later(static_cast<std::size_t>(items));
    std::vector<FrameStats> counts(static_cast<std::size_t>(items));
    auto run = [&](Continuation c, int item, RunScratch& scratch) {
      FrameStats& cs = counts[std::size_t(item)];
      const int x = int(c.pixel % std::uint32_t(w)), y = int(c.pixel / std::uint32_t(w));
      const SceneRay& ray = scratch.ray;
      model_.setRay(x, y, scratch.ray);
      SampleRange ranges[kMaxModalities];
      if (!model_.sl1(ray, ranges)) {
        ++cs.raysMissed;
        return;
      }
      const SpanResult r = dispatchScene(scene, [&]<class T0>() {
        return runSpan<T0>(scene, ray, ranges, c, settings_, scratch.events, later[std::size_t(item)]);
      });
      ++cs.raysCast;
      markCast(c.pixel);
      cs.samples += r.samples;
      image.pixels[c.pixel] = r.color;
    };
    forEachWorkItem(a == first, w, h, tile, settings_.threads, first, last, queue, items, run);
    for (int i = 0; i < items; ++i) {
      fs += counts[std::size_t(i)];
      for (const auto& c : later[std::size_t(i)]) pending[std::size_t(c.frame - first)].push_back(c);
    }
    if (a == first) {
      firstStats = fs;
    } else {  // rays not recast keep the colour of their span
      fs.raysMissed = firstStats.raysMissed;
      fs.raysUnchanged = firstStats.raysCast - fs.raysCast;
    }
    fs.seconds = secondsSince(start);
    sink(a, image, fs);
    // Incoherent data: when nearly every ray's span splits already at the next frame, the spans
    // would split at every frame; the frames after are then cast in full without prediction.
    if (a == first && a < last &&
        double(pending[1].size()) >= CoherentModel::kPlainShare * double(std::max<std::int64_t>(fs.raysCast, 1))) {
      renderPlain(a + 1, last, sink);
      return;
    }
  }
}

}  // namespace tvcast
