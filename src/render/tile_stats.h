#pragma once
#include <cstddef>
#include <vector>

#include "core/parallel.h"
#include "render/frame_stats.h"

namespace tvcast {

// A frame's statistics counted per image tile: each tile's work counts into its own FrameStats,
// and sum() adds them in tile order, so the figures are the same for any thread count.
class TileStats {
 public:
  TileStats(int width, int height, int tile)
      : width_(width), height_(height), tile_(tile), tilesX_((width + tile - 1) / tile),
        tiles_(std::size_t(tilesX_) * std::size_t((height + tile - 1) / tile)) {}

  // forEachTile over the image, fn(x0, y0, x1, y1, stats) with the tile's own stats, cleared first.
  template <class Fn>
  void run(int threads, const Fn& fn) {
    for (FrameStats& s : tiles_) s = FrameStats{};
    forEachTile(width_, height_, tile_, threads, [&](int x0, int y0, int x1, int y1) {
      fn(x0, y0, x1, y1, tiles_[std::size_t(y0 / tile_) * std::size_t(tilesX_) + std::size_t(x0 / tile_)]);
    });
  }
  FrameStats sum() const {
    FrameStats total;
    for (const FrameStats& s : tiles_) total += s;
    return total;
  }

 private:
  int width_, height_, tile_, tilesX_;
  std::vector<FrameStats> tiles_;
};

}  // namespace tvcast
