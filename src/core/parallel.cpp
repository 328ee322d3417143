#include "core/parallel.h"

#include <algorithm>
#include <atomic>
#include <map>
#include <memory>
#include <mutex>
#include <system_error>
#include <thread>

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>
#include <tbb/task_arena.h>

namespace tvcast {

int resolveThreads(int threads) {
  if (threads > 0) return threads;
  return std::max(1, int(std::thread::hardware_concurrency()));
}

namespace {

// oneTBB's arena of n threads (the caller's included), one per thread count for the process: a
// loop then costs a hand-over to threads already running, which matters for the many small loops
// of out-of-core rendering. Loops nested in a loop's items share its threads (work stealing).
struct Arenas {
  std::mutex m;
  std::map<int, std::unique_ptr<tbb::task_arena>> byThreads;
};
Arenas& arenas() {
  static Arenas a;
  return a;
}
tbb::task_arena& arenaOf(int n) {
  Arenas& all = arenas();
  std::lock_guard lock(all.m);
  auto& a = all.byThreads[n];
  if (!a) a = std::make_unique<tbb::task_arena>(n);
  return *a;
}

// startThreads' thread, joined by the first loop (or at exit) before anything else uses the arena.
class Starter {
 public:
  ~Starter() { join(); }
  void start(tbb::task_arena& arena, int n) {
    const std::lock_guard lock(m_);
    if (started_) return;
    started_ = true;
    try {
      thread_ = std::thread([&arena, n] {
        try {
          arena.execute([n] { tbb::parallel_for(0, n, [](int) {}); });
        } catch (...) {  // the first loop meets whatever failed again, on its own thread
        }
      });
    } catch (const std::system_error&) {  // no thread to spare: the first loop sets oneTBB up
      return;
    }
    pending_.store(true, std::memory_order_release);
  }
  void join() {
    if (!pending_.load(std::memory_order_acquire)) return;
    const std::lock_guard lock(m_);
    if (thread_.joinable()) thread_.join();
    pending_.store(false, std::memory_order_release);
  }

 private:
  std::mutex m_;
  std::thread thread_;
  bool started_ = false;
  std::atomic<bool> pending_{false};
};

Starter& starter() {
  arenas();  // made first, so destroyed after the starter (whose thread may use one)
  static Starter s;
  return s;
}

}  // namespace

void startThreads(int threads) {
  const int n = resolveThreads(threads);
  if (n <= 1) return;
  tbb::task_arena& arena = arenaOf(n);
  starter().start(arena, n);
}

void forEachTile(int width, int height, int tileSize, int threads,
                 const std::function<void(int, int, int, int)>& fn) {
  const int tx = (width + tileSize - 1) / tileSize, ty = (height + tileSize - 1) / tileSize;
  const int tiles = tx * ty;
  auto tile = [&](int t) {
    const int x0 = (t % tx) * tileSize, y0 = (t / tx) * tileSize;
    fn(x0, y0, std::min(x0 + tileSize, width), std::min(y0 + tileSize, height));
  };
  const int n = std::min(resolveThreads(threads), std::max(tiles, 1));
  if (n <= 1) {
    for (int t = 0; t < tiles; ++t) tile(t);
    return;
  }
  starter().join();
  // One tile per task, handed out as threads come free; an exception thrown by fn cancels the
  // rest and is rethrown here (oneTBB's rule).
  arenaOf(n).execute([&] {
    tbb::parallel_for(tbb::blocked_range<int>(0, tiles, 1), [&](const tbb::blocked_range<int>& r) {
      for (int t = r.begin(); t < r.end(); ++t) tile(t);
    }, tbb::simple_partitioner());
  });
}

void forEachIndex(int count, int threads, const std::function<void(int)>& fn) {
  forEachTile(count, 1, 1, threads, [&](int i, int, int, int) { fn(i); });
}

}  // namespace tvcast
