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
      camera_(camera),
      settings_(settings),
      classifier_(makeClassifier(sequence, tf, settings.step_mm)),
      indexFromWorld_(glm::inverse(sequence.worldFromIndex())) {
  if (settings.method != Method::BfSl1 && settings.method != Method::BfSl2)
    throw std::invalid_argument("BruteForceRenderer renders bf-sl1 and bf-sl2 only");
}

SampleRange BruteForceRenderer::sl1Range(const IndexRay& ray) const {
  if (!summary_.nonEmptyBox) return {};
  return samplesInBox(ray, *summary_.nonEmptyBox);
}

void BruteForceRenderer::preprocess() {
  const bool sl2 = settings_.method == Method::BfSl2;
  summary_ = TemporalSummary::scan(sequence_, tf_.emptyThreshold, sl2 ? &classifier_ : nullptr);
  if (sl2) {
    const int w = camera_.width, h = camera_.height;
    sl2Ranges_.assign(std::size_t(w) * std::size_t(h), SampleRange{});
    const Dims dims = sequence_.dims();
    const CellGrid& cells = summary_.relevantCells;
    forEachTile(w, h, settings_.tileSize, settings_.threads, [&](int x0, int y0, int x1, int y1) {
      for (int y = y0; y < y1; ++y)
        for (int x = x0; x < x1; ++x) {
          const IndexRay ray = toIndexRay(camera_.ray(x, y), indexFromWorld_, settings_.step_mm);
          const SampleRange r = sl1Range(ray);
          SampleRange out;
          for (int k = r.k0; k <= r.k1; ++k)
            if (cells.at(cellIndex(cells.cells, locate(dims, ray.position(k))))) {
              if (out.empty()) out.k0 = k;
              out.k1 = k;
            }
          sl2Ranges_[std::size_t(y) * std::size_t(w) + std::size_t(x)] = out;
        }
    });
  }
  prepared_ = true;
}

Image BruteForceRenderer::renderFrame(int frame, FrameStats& stats) const {
  if (!prepared_) throw std::logic_error("BruteForceRenderer::renderFrame before preprocess");
  const auto start = std::chrono::steady_clock::now();
  const Volume volume = sequence_.frame(frame);
  const VolumeView view = VolumeView::of(volume);
  const int w = camera_.width, h = camera_.height;
  Image image(w, h);
  const bool sl2 = settings_.method == Method::BfSl2;
  const int tilesX = (w + settings_.tileSize - 1) / settings_.tileSize;
  const int tilesY = (h + settings_.tileSize - 1) / settings_.tileSize;
  std::vector<FrameStats> perTile(std::size_t(tilesX) * std::size_t(tilesY));
  forEachTile(w, h, settings_.tileSize, settings_.threads, [&](int x0, int y0, int x1, int y1) {
    FrameStats& ts = perTile[std::size_t(y0 / settings_.tileSize) * tilesX + std::size_t(x0 / settings_.tileSize)];
    for (int y = y0; y < y1; ++y)
      for (int x = x0; x < x1; ++x) {
        const IndexRay ray = toIndexRay(camera_.ray(x, y), indexFromWorld_, settings_.step_mm);
        const SampleRange r = sl2 ? sl2Ranges_[std::size_t(y) * std::size_t(w) + std::size_t(x)] : sl1Range(ray);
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
