#pragma once
#include <glm/glm.hpp>

#include <string>
#include <vector>

#include "classify/colormap.h"
#include "core/volume.h"

namespace tvcast {

// Per modality: piecewise-linear opacity and colour over the voxel value, an empty threshold and a
// selection. Opacity is given per `opacityUnit_mm` of ray length and corrected for the step.
struct TransferFunction {
  struct OpacityPoint {  // opacity in [0, 1]
    double value, opacity;
    bool operator==(const OpacityPoint&) const = default;
  };
  struct ColorPoint {  // rgb in [0, 1]
    double value;
    glm::dvec3 rgb;
    bool operator==(const ColorPoint&) const = default;
  };

  std::vector<OpacityPoint> opacity;   // value ascending; constant beyond the ends
  std::vector<ColorPoint> colors;      // value ascending; empty: use `colormap` over `colormapRange`
  std::string colormap = "grey";
  ValueRange colormapRange{0.0, 255.0};
  double emptyThreshold = 0.0;          // values < threshold are empty
  std::vector<ValueRange> selection;    // empty: every value is selected
  double opacityUnit_mm = 1.0;

  double opacityAt(double v) const;
  glm::dvec3 colorAt(double v) const;
  bool selected(double v) const;
  bool empty(double v) const { return v < emptyThreshold; }
  bool operator==(const TransferFunction&) const = default;
};

}  // namespace tvcast
