#include "classify/transfer_function.h"

#include <algorithm>
#include <stdexcept>

namespace tvcast {

namespace {
template <class P, class F>
auto piecewise(const std::vector<P>& pts, double v, F get) {
  if (v <= pts.front().value) return get(pts.front());
  if (v >= pts.back().value) return get(pts.back());
  auto hi = std::upper_bound(pts.begin(), pts.end(), v, [](double x, const P& p) { return x < p.value; });
  auto lo = hi - 1;
  const double w = hi->value > lo->value ? (v - lo->value) / (hi->value - lo->value) : 1.0;
  return get(*lo) + (get(*hi) - get(*lo)) * w;
}
}  // namespace

double TransferFunction::opacityAt(double v) const {
  if (opacity.empty()) return 0.0;
  return piecewise(opacity, v, [](const OpacityPoint& p) { return p.opacity; });
}

double TransferFunction::gradientOpacityAt(double magnitude) const {
  if (gradientOpacity.empty()) return 1.0;
  return piecewise(gradientOpacity, magnitude, [](const OpacityPoint& p) { return p.opacity; });
}

glm::dvec3 TransferFunction::colorAt(double v) const {
  if (!colors.empty()) return piecewise(colors, v, [](const ColorPoint& p) { return p.rgb; });
  const auto cm = Colormap::named(colormap);
  if (!cm) throw std::invalid_argument("unknown colormap '" + colormap + "'");
  const double span = colormapRange.hi - colormapRange.lo;
  return cm->at(span > 0 ? (v - colormapRange.lo) / span : 0.0);
}

bool TransferFunction::selected(double v) const {
  if (selection.empty()) return true;
  return std::any_of(selection.begin(), selection.end(), [v](const ValueRange& r) { return r.contains(v); });
}

}  // namespace tvcast
