#include "brute_force_renderer.h"

#include <chrono>
#include <stdexcept>

#include "parallel.h"

namespace tvcast {

Classifier makeClassifier(const Sequence& sequence, const TransferFunction& tf, double step_mm) {
  if (sequence.type() == VoxelType::UInt8) return Classifier(tf, step_mm, {0.0, 255.0}, 256);
  return Classifier(tf, step_mm, sequence.valueRange(), 4096);
}

BruteForceRenderer::BruteForceRenderer(const Sequence& sequence, const TransferFunction& tf, const Camera& camera,
                                       const RenderSettings& settings)
    : sequence_(sequence),
      tf_(tf),
      settings_(settings),
      classifier_(makeClassifier(sequence, tf, settings.step_mm)),
      view_{camera, glm::inverse(sequence.worldFromIndex()), settings.step_mm} {
  if (settings.method != Method::BfSl1 && settings.method != Method::BfSl2)
    throw std::invalid_argument("BruteForceRenderer renders bf-sl1 and bf-sl2 only");
}

void BruteForceRenderer::preprocess() {
  const bool sl2 = settings_.method == Method::BfSl2;
  summary_ = TemporalSummary::scan(sequence_, tf_.emptyThreshold, sl2 ? &classifier_ : nullptr);
  if (sl2) {
    const CellGrid& cells = summary_.relevantCells;
    sl2Ranges_ = sl2Intervals(view_, summary_.nonEmptyBox, sequence_.dims(), cells.cells, settings_,
                              [&cells](std::size_t c) { return cells.at(c); });
  }
  prepared_ = true;
}

void BruteForceRenderer::render(int first, int last, const FrameSink& sink) {
  for (int f = first; f <= last; ++f) {
    FrameStats stats;
    const Image image = renderFrame(f, stats);
    sink(f, image, stats);
  }
}

Image BruteForceRenderer::renderFrame(int frame, FrameStats& stats) const {
  if (!prepared_) throw std::logic_error("BruteForceRenderer::renderFrame before preprocess");
  const auto start = std::chrono::steady_clock::now();
  const Volume volume = sequence_.frame(frame);
  const VolumeView view = VolumeView::of(volume);
  const int w = view_.camera.width, h = view_.camera.height, tile = settings_.tileSize;
  Image image(w, h);
  const bool sl2 = settings_.method == Method::BfSl2;
  const int tilesX = (w + tile - 1) / tile, tilesY = (h + tile - 1) / tile;
  std::vector<FrameStats> perTile(std::size_t(tilesX) * std::size_t(tilesY));
  forEachTile(w, h, tile, settings_.threads, [&](int x0, int y0, int x1, int y1) {
    FrameStats& ts = perTile[std::size_t(y0 / tile) * std::size_t(tilesX) + std::size_t(x0 / tile)];
    for (int y = y0; y < y1; ++y)
      for (int x = x0; x < x1; ++x) {
        const IndexRay ray = view_.ray(x, y);
        const SampleRange r =
            sl2 ? sl2Ranges_[std::size_t(y) * std::size_t(w) + std::size_t(x)] : view_.sl1(ray, summary_.nonEmptyBox);
        if (r.empty()) {
          ++ts.raysMissed;
          continue;
        }
        const RayResult res = castRay(view, ray, r, classifier_, settings_);
        ++ts.raysCast;
        ts.samples += res.samples;
        image.at(x, y) = res.color;
      }
  });
  stats = FrameStats{};
  stats.frame = frame;
  for (const auto& t : perTile) stats += t;
  stats.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  return image;
}

}  // namespace tvcast
