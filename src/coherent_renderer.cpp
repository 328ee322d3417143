#include "coherent_renderer.h"

#include <chrono>
#include <stdexcept>

namespace tvcast {

CoherentRenderer::CoherentRenderer(const ModalityData& data, const Camera& camera, const RenderSettings& settings)
    : trl_(data.trl),
      settings_(settings),
      classifier_(makeClassifier(data.decoded, data.tf, settings.step_mm)),
      view_{camera, glm::inverse(data.trl->layout().worldFromIndex), settings.step_mm} {
  if (settings.method != Method::CohSl1 && settings.method != Method::CohSl2 && settings.method != Method::CohSl3)
    throw std::invalid_argument("CoherentRenderer renders coh-sl1, coh-sl2 and coh-sl3 only");
}

void CoherentRenderer::preprocess() {
  const Dims dims = trl_->dims();
  const Box grid = gridBox(dims);
  sampleBox_.reset();
  if (trl_->nonEmptyVoxels()) sampleBox_ = sampleBoxAround(*trl_->nonEmptyVoxels(), grid.lo, grid.hi);
  activity_ = CellActivity::build(*trl_, classifier_);
  if (settings_.method == Method::CohSl3) bricks_ = BrickGrid::build(activity_);
  const int w = view_.camera.width, h = view_.camera.height;
  if (settings_.method == Method::CohSl2) {
    baseIntervals_ = sl2Intervals(view_, sampleBox_, dims, activity_.cells, settings_,
                                  [this](std::size_t c) { return activity_.everActive(c); });
  } else {
    baseIntervals_.assign(std::size_t(w) * std::size_t(h), {});
    forEachTile(w, h, settings_.tileSize, settings_.threads, [&](int x0, int y0, int x1, int y1) {
      for (int y = y0; y < y1; ++y)
        for (int x = x0; x < x1; ++x)
          baseIntervals_[std::size_t(y) * std::size_t(w) + std::size_t(x)] = view_.sl1(view_.ray(x, y), sampleBox_);
    });
  }
}

void CoherentRenderer::render(int first, int last, const FrameSink& sink) {
  if (activity_.frames != trl_->frames()) throw std::logic_error("CoherentRenderer::render before preprocess");
  const int w = view_.camera.width, h = view_.camera.height, tile = settings_.tileSize;
  const bool refine = settings_.method == Method::CohSl3;
  TBuffer tbuf(w, h);
  tbuf.interval = baseIntervals_;
  std::fill(tbuf.next.begin(), tbuf.next.end(), std::uint16_t(first));
  Image image(w, h);
  const int tilesX = (w + tile - 1) / tile, tilesY = (h + tile - 1) / tile;
  std::vector<FrameStats> perTile(std::size_t(tilesX) * std::size_t(tilesY));
  for (int t = first; t <= last; ++t) {
    const auto start = std::chrono::steady_clock::now();
    trl_->seek(t);
    activity_.seek(t);
    const VolumeView volume{trl_->currentData(), trl_->type(), trl_->dims()};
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
          const RayPrediction r =
              castRayPredict(volume, view_.ray(x, y), interval, classifier_, settings_, activity_, t,
                             refine ? &bricks_ : nullptr);
          ++ts.raysCast;
          ts.samples += r.samples;
          image.pixels[p] = r.color;
          tbuf.next[p] = r.next >= activity_.frames ? TBuffer::kNever : std::uint16_t(r.next);
          if (refine) interval = r.refined;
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
