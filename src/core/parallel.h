#pragma once
#include <functional>

namespace tvcast {

// Runs fn(x0, y0, x1, y1) over the image's tiles ([x0, x1) x [y0, y1)) on `threads` threads
// (0: hardware concurrency), tiles handed out dynamically. fn must only write its own tile's
// pixels, so the result does not depend on the thread count.
void forEachTile(int width, int height, int tileSize, int threads,
                 const std::function<void(int, int, int, int)>& fn);

// Runs fn(i) for 0 <= i < count on `threads` threads, the indices handed out dynamically (one
// work item each; a single item runs on the calling thread). fn must only write what item i owns.
void forEachIndex(int count, int threads, const std::function<void(int)>& fn);

int resolveThreads(int threads);

// Sets up oneTBB and its workers for loops on `threads` threads (0: hardware concurrency) on a
// thread of its own, so that the set-up (oneTBB loading its allocator and starting its workers)
// overlaps what the caller does next, such as reading a study (loadStudy calls it). The first
// loop afterwards waits for it to end. Once per process; one thread: nothing to set up.
void startThreads(int threads);

}  // namespace tvcast
