#pragma once
#include <glm/glm.hpp>

#include <optional>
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

  // Blinn-Phong lighting of the samples by the gradient of the modality's own field
  // (docs/exactness.md §7). Colours are scaled by ambient + diffuse * max(N.L, 0) and gain
  // specular * max(N.H, 0)^shininess of white, premultiplied by the sample's opacity. N faces the
  // viewer (two-sided). Light: along the camera's forward axis (a headlight), or from `light` (a
  // world LPS direction towards it).
  struct Shading {
    double ambient = 0.25, diffuse = 0.75, specular = 0.3, shininess = 24.0;
    std::optional<glm::dvec3> light;  // unit length; nullopt: at the eye
    bool operator==(const Shading&) const = default;
  };
  std::optional<Shading> shading;       // nullopt: unshaded (emission)
  // Opacity scale over the gradient magnitude (value units per mm), in [0, 1], ascending values;
  // empty: 1 everywhere.
  std::vector<OpacityPoint> gradientOpacity;

  double opacityAt(double v) const;
  double gradientOpacityAt(double magnitude) const;
  // Whether a sample needs the field's gradient: shaded, or a gradient opacity.
  bool usesGradient() const { return shading.has_value() || !gradientOpacity.empty(); }
  glm::dvec3 colorAt(double v) const;
  bool selected(double v) const;
  bool empty(double v) const { return v < emptyThreshold; }
  bool operator==(const TransferFunction&) const = default;
};

}  // namespace tvcast
