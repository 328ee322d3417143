#include "render/render_settings.h"

namespace tvcast {

std::string toString(Method m) {
  switch (m) {
    case Method::BfSl1: return "bf-sl1";
    case Method::BfSl2: return "bf-sl2";
    case Method::CohSl1: return "coh-sl1";
    case Method::CohSl2: return "coh-sl2";
    case Method::CohSl3: return "coh-sl3";
    case Method::Simul: return "simul";
  }
  return "?";
}

bool parseMethod(const std::string& s, Method& out) {
  for (auto m : kAllMethods)
    if (toString(m) == s) {
      out = m;
      return true;
    }
  return false;
}

}  // namespace tvcast
