#pragma once
#include <glm/glm.hpp>

#include <optional>
#include <string>
#include <vector>

namespace tvcast {

// A named colour ramp over x in [0, 1], linear RGB in [0, 1].
struct Colormap {
  std::string name;
  std::vector<std::pair<double, glm::dvec3>> stops;  // x ascending, first 0, last 1

  glm::dvec3 at(double x) const;
  static std::optional<Colormap> named(const std::string& name);
  static std::vector<std::string> names();
};

}  // namespace tvcast
