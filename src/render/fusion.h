#pragma once
#include <cstdint>
#include <string>

#include "core/rgba.h"

namespace tvcast {

// At most this many modalities in one study; a combination of them is a bit mask.
inline constexpr int kMaxModalities = 4;
using ModalityMask = std::uint8_t;

// How the classified samples of several modalities at one point combine into one sample, before
// compositing along the ray (sample-level fusion, so depth ordering stays correct).
enum class FusionMode {
  Overlay,  // the study's later modalities over the earlier ones: s = s_top over s_below
  Mix,      // opacity-weighted colours, opacity 1 - prod(1 - a_i)
};
std::string toString(FusionMode m);
bool parseFusionMode(const std::string& s, FusionMode& out);

// Fuses the premultiplied samples s[m] of the modalities in `mask` (bit m: modality m).
// Contributions with zero opacity are left out, so a modality that contributes nothing gives
// the same bits as one that is not sampled; a single contribution is returned unchanged.
inline Rgba fuseSamples(FusionMode mode, const Rgba* s, ModalityMask mask) {
  Rgba out;
  int count = 0;
  float sumA = 0.0f, transparency = 1.0f;
  for (int m = 0; mask; ++m, mask >>= 1) {
    if (!(mask & 1u) || !(s[m].a > 0.0f)) continue;
    const Rgba& c = s[m];
    if (count++ == 0) {
      out = c;
      sumA = c.a;
      transparency = 1.0f - c.a;
      continue;
    }
    if (mode == FusionMode::Overlay) {
      const float t = 1.0f - c.a;
      out = {c.r + t * out.r, c.g + t * out.g, c.b + t * out.b, c.a + t * out.a};
    } else {  // premultiplied colours summed; normalized below
      out.r += c.r;
      out.g += c.g;
      out.b += c.b;
      sumA += c.a;
      transparency *= 1.0f - c.a;
    }
  }
  if (mode == FusionMode::Mix && count > 1) {
    const float a = 1.0f - transparency, scale = a / sumA;
    out = {out.r * scale, out.g * scale, out.b * scale, a};
  }
  return out;
}

}  // namespace tvcast
