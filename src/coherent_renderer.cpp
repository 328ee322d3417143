#include "coherent_renderer.h"

#include <chrono>
#include <stdexcept>

namespace tvcast {

CoherentRenderer::CoherentRenderer(const ModalityData& data, const Camera& camera, const RenderSettings& settings)
    : model_(data, camera, settings), settings_(settings) {
  if (settings.method != Method::CohSl1 && settings.method != Method::CohSl2 && settings.method != Method::CohSl3)
    throw std::invalid_argument("CoherentRenderer renders coh-sl1, coh-sl2 and coh-sl3 only");
}

void CoherentRenderer::preprocess() {
  const Dims dims = model_.trl->dims();
  model_.prepare(settings_.method == Method::CohSl3);
  const int w = model_.view.camera.width, h = model_.view.camera.height;
  if (settings_.method == Method::CohSl2) {
    baseIntervals_ = sl2Intervals(model_.view, model_.sampleBox, dims, model_.activity.cells, settings_,
                                  [this](std::size_t c) { return model_.activity.everActive(c); });
  } else {
    baseIntervals_.assign(std::size_t(w) * std::size_t(h), {});
    forEachTile(w, h, settings_.tileSize, settings_.threads, [&](int x0, int y0, int x1, int y1) {
      for (int y = y0; y < y1; ++y)
        for (int x = x0; x < x1; ++x)
          baseIntervals_[std::size_t(y) * std::size_t(w) + std::size_t(x)] = model_.view.sl1(model_.view.ray(x, y), model_.sampleBox);
    });
  }
}

void CoherentRenderer::render(int first, int last, const FrameSink& sink) {
  if (!model_.prepared()) throw std::logic_error("CoherentRenderer::render before preprocess");
  const int w = model_.view.camera.width, h = model_.view.camera.height, tile = settings_.tileSize;
  const bool refine = settings_.method == Method::CohSl3;
  TBuffer tbuf(w, h);
  tbuf.interval = baseIntervals_;
  std::fill(tbuf.next.begin(), tbuf.next.end(), std::uint16_t(first));
  const int frames = model_.activity.frames;
  for (std::size_t p = 0; p < tbuf.resume.size(); ++p) tbuf.resume[p] = RayResume::fromStart(tbuf.interval[p], frames);
  Image image(w, h);
  const int tilesX = (w + tile - 1) / tile, tilesY = (h + tile - 1) / tile;
  std::vector<FrameStats> perTile(std::size_t(tilesX) * std::size_t(tilesY));
  for (int t = first; t <= last; ++t) {
    const auto start = std::chrono::steady_clock::now();
    model_.trl->seek(t);
    model_.activity.seek(t);
    const VolumeView volume{model_.trl->currentData(), model_.trl->type(), model_.trl->dims()};
    std::fill(perTile.begin(), perTile.end(), FrameStats{});
    forEachTile(w, h, tile, settings_.threads, [&](int x0, int y0, int x1, int y1) {
      FrameStats& ts = perTile[std::size_t(y0 / tile) * std::size_t(tilesX) + std::size_t(x0 / tile)];
      for (int y = y0; y < y1; ++y)
        for (int x = x0; x < x1; ++x) {
          const std::size_t p = std::size_t(y) * std::size_t(w) + std::size_t(x);
          SampleRange& interval = tbuf.interval[p];
          if (tbuf.next[p] != t) {
            ++(interval.empty() ? ts.raysMissed : ts.raysUnchanged);
            continue;
          }
          if (interval.empty()) {  // SL3 may leave a due ray nothing to sample: it is transparent now
            image.pixels[p] = {};
            tbuf.next[p] = TBuffer::kNever;
            ++ts.raysMissed;
            continue;
          }
          const RayPrediction r = castRayPredict(volume, model_.view.ray(x, y), interval, model_.classifier,
                                                 settings_, model_.activity, t, tbuf.resume[p],
                                                 refine ? &model_.bricks : nullptr);
          ++ts.raysCast;
          ts.samples += r.samples;
          image.pixels[p] = r.color;
          tbuf.next[p] = r.next >= frames ? TBuffer::kNever : std::uint16_t(r.next);
          if (refine) interval = r.refined;
          tbuf.resume[p] = r.restart ? RayResume::fromStart(interval, frames) : r.resume;
        }
    });
    FrameStats stats;
    stats.frame = t;
    for (const auto& s : perTile) stats += s;
    stats.tbufferBytes = std::int64_t(tbuf.bytes());
    stats.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    sink(t, image, stats);
  }
}

}  // namespace tvcast
