#include "parallel.h"

#include <algorithm>
#include <atomic>
#include <exception>
#include <mutex>
#include <thread>
#include <vector>

namespace tvcast {

int resolveThreads(int threads) {
  if (threads > 0) return threads;
  return std::max(1, int(std::thread::hardware_concurrency()));
}

void forEachTile(int width, int height, int tileSize, int threads,
                 const std::function<void(int, int, int, int)>& fn) {
  const int tx = (width + tileSize - 1) / tileSize, ty = (height + tileSize - 1) / tileSize;
  const int tiles = tx * ty;
  std::atomic<int> next{0};
  std::exception_ptr error;
  std::mutex errorMutex;
  auto worker = [&] {
    for (int t = next++; t < tiles; t = next++) {
      const int x0 = (t % tx) * tileSize, y0 = (t / tx) * tileSize;
      try {
        fn(x0, y0, std::min(x0 + tileSize, width), std::min(y0 + tileSize, height));
      } catch (...) {
        std::lock_guard lock(errorMutex);
        if (!error) error = std::current_exception();
        next = tiles;
      }
    }
  };
  const int n = std::min(resolveThreads(threads), std::max(tiles, 1));
  std::vector<std::thread> pool;
  for (int i = 1; i < n; ++i) pool.emplace_back(worker);
  worker();
  for (auto& th : pool) th.join();
  if (error) std::rethrow_exception(error);
}

}  // namespace tvcast
