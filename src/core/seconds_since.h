#pragma once
#include <chrono>

namespace tvcast {

// Wall-clock seconds from t to now, on the steady clock (the timings of frames, pre-processing and
// benches).
inline double secondsSince(std::chrono::steady_clock::time_point t) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t).count();
}

}  // namespace tvcast
