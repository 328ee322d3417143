#pragma once
#include <optional>

namespace tvcast {

// A range of ray parameter t (mm along the ray) with the range of values found there,
// as Open VKL's interval iterators report them.
struct Interval {
  double t0 = 0.0, t1 = 0.0;       // t0 <= t1
  float valueLo = 0.0f, valueHi = 0.0f;
  bool empty() const { return !(t0 <= t1); }
};

}  // namespace tvcast
