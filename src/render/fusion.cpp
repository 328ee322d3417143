#include "render/fusion.h"

namespace tvcast {

std::string toString(FusionMode m) { return m == FusionMode::Overlay ? "overlay" : "mix"; }

bool parseFusionMode(const std::string& s, FusionMode& out) {
  if (s != "overlay" && s != "mix") return false;
  out = s == "overlay" ? FusionMode::Overlay : FusionMode::Mix;
  return true;
}

}  // namespace tvcast
