#include "render/scene_sampler.h"

#include <variant>

namespace tvcast {

VolumeView VolumeView::of(const Volume& v) {
  VolumeView view;
  view.type = v.type();
  view.dims = v.dims();
  std::visit([&view](const auto& s) { view.data = s.data(); }, v.storage());
  return view;
}

}  // namespace tvcast
