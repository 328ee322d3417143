#pragma once
#include <memory>

#include "core/camera.h"
#include "render/activity_cache.h"
#include "render/render_settings.h"
#include "render/renderer.h"
#include "render/scene.h"

namespace tvcast {

// The renderer of settings.method for one view of a scene; the TRL methods keep their cell
// activity in `cache` when given one (ActivityCache).
std::unique_ptr<Renderer> makeRenderer(const Scene& scene, const Camera& camera, const RenderSettings& settings,
                                       ActivityCache* cache = nullptr);
// A scene of one modality.
std::unique_ptr<Renderer> makeRenderer(const ModalityData& data, const Camera& camera, const RenderSettings& settings);

}  // namespace tvcast
