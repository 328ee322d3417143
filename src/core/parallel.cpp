#include "core/parallel.h"

#include <algorithm>
#include <atomic>
#include <condition_variable>
#include <exception>
#include <mutex>
#include <thread>
#include <vector>

namespace tvcast {

int resolveThreads(int threads) {
  if (threads > 0) return threads;
  return std::max(1, int(std::thread::hardware_concurrency()));
}

namespace {

// Workers kept for the process: a parallel loop costs a wake-up instead of starting threads, which
// matters for the many small loops of out-of-core rendering (one per block and frame). One loop
// at a time uses them; a loop started while they are busy (another thread's, or one nested in a
// tile) runs its tiles on the calling thread.
class WorkerPool {
 public:
  static WorkerPool& instance() {
    static WorkerPool pool;
    return pool;
  }
  // Runs job() on `helpers` workers besides the caller's own call; false when the pool is busy.
  bool run(int helpers, const std::function<void()>& job) {
    std::unique_lock busy(busy_, std::try_to_lock);
    if (!busy.owns_lock() || inWorker_) return false;
    {
      std::lock_guard lock(m_);
      while (int(workers_.size()) < helpers) workers_.emplace_back([this, i = int(workers_.size())] { loop(i); });
      job_ = &job;
      helpers_ = helpers;
      pending_ = helpers;
      ++generation_;
    }
    wake_.notify_all();
    job();
    std::unique_lock lock(m_);
    done_.wait(lock, [&] { return pending_ == 0; });
    job_ = nullptr;
    return true;
  }
  ~WorkerPool() {
    {
      std::lock_guard lock(m_);
      stop_ = true;
    }
    wake_.notify_all();
    for (auto& t : workers_) t.join();
  }

 private:
  void loop(int index) {
    inWorker_ = true;
    std::uint64_t seen = 0;
    for (;;) {
      const std::function<void()>* job = nullptr;
      {
        std::unique_lock lock(m_);
        wake_.wait(lock, [&] { return stop_ || (generation_ != seen && index < helpers_); });
        if (stop_) return;
        seen = generation_;
        job = job_;
      }
      (*job)();
      std::lock_guard lock(m_);
      if (--pending_ == 0) done_.notify_one();
    }
  }

  std::mutex busy_;  // held by the loop using the pool
  std::mutex m_;
  std::condition_variable wake_, done_;
  std::vector<std::thread> workers_;
  const std::function<void()>* job_ = nullptr;
  int helpers_ = 0, pending_ = 0;
  std::uint64_t generation_ = 0;
  bool stop_ = false;
  static thread_local bool inWorker_;
};

thread_local bool WorkerPool::inWorker_ = false;

}  // namespace

void forEachTile(int width, int height, int tileSize, int threads,
                 const std::function<void(int, int, int, int)>& fn) {
  const int tx = (width + tileSize - 1) / tileSize, ty = (height + tileSize - 1) / tileSize;
  const int tiles = tx * ty;
  std::atomic<int> next{0};
  std::exception_ptr error;
  std::mutex errorMutex;
  const std::function<void()> worker = [&] {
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
  if (n <= 1 || !WorkerPool::instance().run(n - 1, worker)) worker();
  if (error) std::rethrow_exception(error);
}

void forEachIndex(int count, int threads, const std::function<void(int)>& fn) {
  forEachTile(count, 1, 1, threads, [&](int i, int, int, int) { fn(i); });
}

}  // namespace tvcast
