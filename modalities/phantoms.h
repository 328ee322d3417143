#pragma once
#include <cstdint>
#include <vector>

#include "core/sequence.h"

namespace tvcast {

// The paper's phantoms: procedural, deterministic, uint8, 1 mm voxels centred on the world origin.
// Empty space is 0; every phantom value inside its object is >= 1.

// A sphere filling the cube, full of varying values whose layers freeze from the outside in:
// the layer at radius r stops changing at frame ceil((frames-1) * (1 - r/R)) and stays constant.
Sequence makeFireball(int size = 100, int frames = 10);

// A ball of constant values (a radial profile 255 at the centre to 100 at the rim, radius
// 0.15*size) moving across the volume from one side to the other in whole-voxel steps.
Sequence makeMovingball(int size = 128, int frames = 20);

// Random uint8 values for the stability suite: dims voxels of `spacing` mm centred on the origin,
// each voxel's value drawn from a seeded generator (a share `empty` of them 0), and at each frame
// every voxel redrawn with probability `change` (1: every voxel changes at every frame).
Sequence makeNoise(const Dims& dims, int frames, double change, double empty, std::uint32_t seed,
                   const glm::dvec3& spacing = glm::dvec3(1.0));

// Fireball and movingball as two modalities of one study.
std::vector<Sequence> makeMultiball(int size = 100, int frames = 10);

// Limits that refuse absurd phantom requests before allocating.
inline constexpr int kMaxPhantomSize = 1024;
inline constexpr int kMaxPhantomFrames = 10000;

}  // namespace tvcast
