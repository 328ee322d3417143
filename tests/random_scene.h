#pragma once
// Seeded random scenes for the property tests: small 4D volumes whose values straddle the empty
// threshold and the selection bounds, with random changes, geometry, transfer functions and cameras.
#include <random>

#include "classify/transfer_function.h"
#include "core/camera.h"
#include "core/sequence.h"
#include "render/render_settings.h"
#include "render/scene.h"
#include "study/region.h"

namespace tvcast::scenes {

struct RandomScene {
  Sequence sequence;
  TransferFunction tf;
  Camera camera;
  RenderSettings settings;
};

// frames > 0 fixes the number of frames (else 1 to 6 at random).
RandomScene makeRandomScene(unsigned seed, int frames = 0);

// The fireball study's transfer function (hot, selection [60, 255]) and an oblique view of the
// phantoms (centred on the world origin) from `distance` mm, size x size pixels.
TransferFunction fireballTf();
Camera obliqueCamera(double distance, int size);

// A random region around a point (world mm): planes, boxes and an atlas of random labels (nearest
// or smooth), combined.
Region randomRegion(std::mt19937& rng, const glm::dvec3& centre, double radius, int depth = 0);

}  // namespace tvcast::scenes
