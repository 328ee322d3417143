#pragma once
#include <glm/glm.hpp>

#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include "study/region.h"

namespace tvcast {

// A region as the study gives it (before any atlas is read). JSON forms, world mm:
//   {"plane": {"point": [x, y, z], "normal": [x, y, z]}}     keeps the side the normal points to
//   {"box": {"center": [x, y, z], "size": [x, y, z], "axes": [[3], [3], [3]]}}   axes optional
//   {"labels": {"atlas": "aal.nii.gz", "names": "aal.nii.txt", "match": ["*_L"]}}  or "values": [..];
//     "smooth": true: inside where the label mask's trilinear value is >= 0.5 (else the nearest label)
//   {"intersection": [...]}, {"union": [...]}, {"complement": {...}}
struct RegionSpec {
  Region::Kind kind = Region::Kind::Plane;
  glm::dvec3 point{0.0}, normal{1.0, 0.0, 0.0};
  glm::dvec3 center{0.0}, size{0.0};
  glm::dmat3 axes{1.0};
  std::filesystem::path atlas, labelNames;  // resolved against the study file
  std::vector<std::string> match;           // name patterns with '*'
  std::vector<int> values;                  // label values
  bool smooth = false;
  std::vector<RegionSpec> children;
  std::string path;                         // JSON path, for errors
};

// How deep regions may nest (intersection, union, complement).
inline constexpr int kMaxRegionDepth = 32;

// A region and the modalities it clips (by name).
struct RegionUse {
  RegionSpec region;
  std::vector<std::string> applyTo;
  std::string path;
};

}  // namespace tvcast
