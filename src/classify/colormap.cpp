#include "classify/colormap.h"

#include <algorithm>

namespace tvcast {

glm::dvec3 Colormap::at(double x) const {
  x = std::clamp(x, 0.0, 1.0);
  for (std::size_t s = 1; s < stops.size(); ++s) {
    if (x <= stops[s].first) {
      const double x0 = stops[s - 1].first, x1 = stops[s].first;
      const double w = x1 > x0 ? (x - x0) / (x1 - x0) : 1.0;
      return glm::mix(stops[s - 1].second, stops[s].second, w);
    }
  }
  return stops.back().second;
}

std::optional<Colormap> Colormap::named(const std::string& name) {
  using V = glm::dvec3;
  if (name == "grey" || name == "gray") return Colormap{"grey", {{0.0, V(0)}, {1.0, V(1)}}};
  if (name == "hot")
    return Colormap{"hot", {{0.0, V(0, 0, 0)}, {0.375, V(1, 0, 0)}, {0.75, V(1, 1, 0)}, {1.0, V(1, 1, 1)}}};
  // PET-style rainbow (as in AMIDE's and MRIcroGL's "spectrum"): black, violet, blue, green, yellow, red, white.
  if (name == "rainbow")
    return Colormap{"rainbow",
                    {{0.0, V(0, 0, 0)},
                     {0.15, V(0.45, 0, 0.6)},
                     {0.3, V(0, 0, 1)},
                     {0.5, V(0, 0.85, 0)},
                     {0.7, V(1, 1, 0)},
                     {0.88, V(1, 0, 0)},
                     {1.0, V(1, 1, 1)}}};
  if (name == "bone")
    return Colormap{"bone", {{0.0, V(0, 0, 0)}, {0.375, V(0.32, 0.32, 0.45)}, {0.75, V(0.66, 0.78, 0.78)},
                             {1.0, V(1, 1, 1)}}};
  return std::nullopt;
}

std::vector<std::string> Colormap::names() { return {"grey", "hot", "rainbow", "bone"}; }

}  // namespace tvcast
