#pragma once
#include <cstddef>

namespace tvcast {

// Pixels numbered tile by tile, as forEachTile casts them: tiles of `tile` pixels a side, row-major
// within a tile and tile after tile in row-major order (the last row and column of tiles padded to
// whole tiles). A tile's per-pixel records then lie together, so that its cast streams them; in
// image order each of a 16-pixel tile's rows read two fresh cache lines per array. BF-SL1 keeps its
// SL1 ranges and step scales so: its next frames about 2 % faster than in image order (tvcast
// bench studies/fireball.json --methods bf-sl1 --repeat 3, binaries of both in alternation).
struct TileOrder {
  int tile;          // pixels per tile side, > 0
  int tilesX;        // tiles per row of the image
  std::size_t size;  // records: whole tiles over the image

  TileOrder(int width, int height, int tileSize)
      : tile(tileSize), tilesX((width + tileSize - 1) / tileSize),
        size(std::size_t(tilesX) * std::size_t((height + tileSize - 1) / tileSize) * std::size_t(tileSize) *
             std::size_t(tileSize)) {}
  // The record of the tile's first pixel (x0, y0: a tile's corner, multiples of `tile`); pixel
  // (x0 + dx, y0 + dy) of it is at + dy * tile + dx.
  std::size_t tileStart(int x0, int y0) const {
    return (std::size_t(y0 / tile) * std::size_t(tilesX) + std::size_t(x0 / tile)) * std::size_t(tile) *
           std::size_t(tile);
  }
  // Any pixel's record (two divisions: for loops that do not go tile by tile).
  std::size_t at(int x, int y) const {
    return tileStart(x - x % tile, y - y % tile) + std::size_t(y % tile) * std::size_t(tile) + std::size_t(x % tile);
  }
};

}  // namespace tvcast
