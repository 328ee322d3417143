#pragma once

namespace tvcast {

// Colour with opacity; premultiplied by opacity where a comment says so.
struct Rgba {
  float r = 0, g = 0, b = 0, a = 0;
  bool operator==(const Rgba&) const = default;
};

}  // namespace tvcast
