#include "simul_renderer.h"

#include <chrono>
#include <stdexcept>

#include "compositing.h"

namespace tvcast {

SimulRenderer::SimulRenderer(const ModalityData& data, const Camera& camera, const RenderSettings& settings)
    : model_(data, camera, settings), settings_(settings) {
  if (settings.method != Method::Simul) throw std::invalid_argument("SimulRenderer renders simul only");
}

void SimulRenderer::preprocess() { model_.prepare(true); }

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

// Runs one span at its frame (the TRL's and the activity's cursor frame), pushing the later spans
// it splits off.
template <class T>
SpanResult runSpan(const T* volume, const Dims& dims, const IndexRay& ray, int k1, Continuation c,
                   const Classifier& classifier, const RenderSettings& settings, const CellActivity& act,
                   const BrickGrid& bricks, std::vector<int>& events, std::vector<Continuation>& later) {
  const float maxA = settings.maxOpacity;
  const Interpolation interp = settings.interpolation;
  const int a = c.frame;
  Rgba acc = c.acc;
  int last = c.last, samples = 0;
  for (int k = c.k; k <= k1; ++k) {
    const CellPosition cp = locate(dims, ray.position(k));
    const int skip = bricks.skipFrom(ray, cp, k, a);
    if (skip >= 0) {
      k = skip - 1;
      continue;
    }
    const std::size_t cell = cellIndex(act.cells, cp);
    if (!act.everActive(cell)) continue;             // exactly zero at every frame
    const CellActivity::State cs = act.state[cell];  // cursor at a
    if (!CellActivity::activeFrom(cs, a)) continue;  // exactly zero at every frame of the span
    if (cs.next <= last) {
      events.clear();
      act.relevantChangesIn(cell, a, last, events);
      for (std::size_t e = events.size(); e-- > 0;) {
        later.push_back(Continuation{c.pixel, k, events[e], last, acc});
        last = events[e] - 1;
      }
    }
    const float f = sampleAt(volume, dims, cp, interp);
    ++samples;
    if (compositeSample(acc, classifier.classify(f), maxA)) break;
  }
  return {acc, samples};
}

}  // namespace

void SimulRenderer::render(int first, int last, const FrameSink& sink) {
  if (!model_.prepared()) throw std::logic_error("SimulRenderer::render before preprocess");
  const int w = model_.view.camera.width, h = model_.view.camera.height, tile = settings_.tileSize;
  const int nf = last - first + 1;
  // Frame a's image is final once frame a's spans have run: every span covering a starts at or
  // before a. Each span writes its first frame; later frames start as the frame before.
  Image image(w, h);
  FrameStats firstStats;
  std::vector<std::vector<Continuation>> pending(static_cast<std::size_t>(nf));  // by frame - first
  std::vector<Continuation> queue;
  constexpr int kChunk = 2048;  // continuations per work item after the first frame
  const int tilesX = (w + tile - 1) / tile, tilesY = (h + tile - 1) / tile;

  for (int a = first; a <= last; ++a) {
    const auto start = std::chrono::steady_clock::now();
    FrameStats fs;
    fs.frame = a;
    model_.trl->seek(a);
    model_.activity.seek(a);
    queue.swap(pending[std::size_t(a - first)]);
    pending[std::size_t(a - first)].clear();
    // Work items: image tiles at the first frame (every ray starts there), queue chunks after.
    const int items = a == first ? tilesX * tilesY : (int(queue.size()) + kChunk - 1) / kChunk;
    std::vector<std::vector<Continuation>> later(static_cast<std::size_t>(items));
    std::vector<FrameStats> counts(static_cast<std::size_t>(items));
    std::visit(
        [&](const auto& d) {
          const auto* volume = d.current.data();
          auto run = [&](Continuation c, int item, std::vector<int>& events) {
            FrameStats& cs = counts[std::size_t(item)];
            const int x = int(c.pixel % std::uint32_t(w)), y = int(c.pixel / std::uint32_t(w));
            const IndexRay ray = model_.view.ray(x, y);
            const SampleRange range = model_.view.sl1(ray, model_.sampleBox);
            if (range.empty()) {
              ++cs.raysMissed;
              return;
            }
            if (c.k == INT32_MIN) c.k = range.k0;
            const SpanResult r = runSpan(volume, model_.trl->dims(), ray, range.k1, c, model_.classifier, settings_, model_.activity,
                                         model_.bricks, events, later[std::size_t(item)]);
            ++cs.raysCast;
            cs.samples += r.samples;
            image.pixels[c.pixel] = r.color;
          };
          if (a == first) {
            forEachTile(w, h, tile, settings_.threads, [&](int x0, int y0, int x1, int y1) {
              std::vector<int> events;
              const int item = (y0 / tile) * tilesX + x0 / tile;
              for (int y = y0; y < y1; ++y)
                for (int x = x0; x < x1; ++x)
                  run(Continuation{std::uint32_t(y * w + x), INT32_MIN, first, last, {}}, item, events);
            });
          } else {
            forEachTile(items, 1, 1, settings_.threads, [&](int c0, int, int c1, int) {
              std::vector<int> events;
              for (int c = c0; c < c1; ++c)
                for (int i = c * kChunk; i < std::min(int(queue.size()), (c + 1) * kChunk); ++i)
                  run(queue[std::size_t(i)], c, events);
            });
          }
        },
        model_.trl->data());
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
    fs.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    sink(a, image, fs);
  }
}

}  // namespace tvcast
