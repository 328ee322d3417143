#pragma once
#include "core/rgba.h"

namespace tvcast {

// Front-to-back "over" of one classified (premultiplied) sample onto the accumulated colour; true
// once the accumulated opacity reaches maxOpacity (early ray termination). Every method composites
// through this one function, so all of them do the same arithmetic in the same order. A zero
// sample leaves `acc` exactly as it was.
inline bool compositeSample(Rgba& acc, const Rgba& s, float maxOpacity) {
  if (!(s.a > 0.0f)) return false;
  const float t = 1.0f - acc.a;
  acc.r += t * s.r;
  acc.g += t * s.g;
  acc.b += t * s.b;
  acc.a += t * s.a;
  return acc.a >= maxOpacity;
}

}  // namespace tvcast
