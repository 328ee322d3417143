#pragma once
#include <bit>
#include <cstdint>

#include "core/rgba.h"

namespace tvcast {

// How a ray's samples make its pixel: front-to-back emission-absorption ("over"), or the maximum
// intensity projection of the classified samples' values.
enum class Compositing { Emission, Mip };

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

// MIP: a ray's accumulator holds, in channel m (r, g, b, a for modalities 0..3), the maximum value
// of modality m's samples that classify to non-zero, as an order key: an unsigned integer that
// grows with the value, kept in the channel's bits. Key 0 (the bits of 0.0f, so Rgba{}) is "no
// sample yet"; every float value has a key > 0. The maximum is associative, so a cast resumed from
// an accumulator in the middle of a ray gives the same bits as one from the start.
inline std::uint32_t mipKey(float v) {
  const std::uint32_t b = std::bit_cast<std::uint32_t>(v);
  return (b & 0x80000000u) ? ~b : (b | 0x80000000u);
}
inline float mipValueOfKey(std::uint32_t key) {
  return std::bit_cast<float>((key & 0x80000000u) ? (key & 0x7FFFFFFFu) : ~key);
}
inline float* mipChannel(Rgba& acc, int m) { return m == 0 ? &acc.r : m == 1 ? &acc.g : m == 2 ? &acc.b : &acc.a; }
inline const float* mipChannel(const Rgba& acc, int m) { return mipChannel(const_cast<Rgba&>(acc), m); }
// Takes value v of modality m (classified non-zero) into the accumulator.
inline void mipTake(Rgba& acc, int m, float v) {
  float* c = mipChannel(acc, m);
  const std::uint32_t k = mipKey(v);
  if (k > std::bit_cast<std::uint32_t>(*c)) *c = std::bit_cast<float>(k);
}
// Whether modality m has a sample in the accumulator, and its maximum value.
inline bool mipMaximum(const Rgba& acc, int m, float& v) {
  const std::uint32_t k = std::bit_cast<std::uint32_t>(*mipChannel(acc, m));
  if (k == 0) return false;
  v = mipValueOfKey(k);
  return true;
}

}  // namespace tvcast
