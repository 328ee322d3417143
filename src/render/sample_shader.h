#pragma once
#include <glm/glm.hpp>

#include <cstddef>
#include <cstdint>
#include <memory>
#include <vector>

#include "classify/transfer_function.h"
#include "core/rgba.h"
#include "core/volume.h"
#include "render/sampler.h"

namespace tvcast {

// Shading (docs/exactness.md §7), as VTK's ray casters do it: lit at the voxels, the lighting
// interpolated over the sample's cell with the sample's own weights. A voxel's normal is the
// gradient of the modality's field by central differences in index space (an axis's end voxels
// difference against themselves), taken to world space by the inverse transpose of
// worldFromIndex's linear part, so anisotropic and rotated grids light correctly. The light and
// the viewer are directional for the view: the viewer along the camera's forward axis, the light
// there too (a headlight) unless the transfer function gives a direction.

// Index-space gradient at voxel (i, j, k), 0 <= i < nx; get(offset) is the voxel at a linear offset.
template <class Get>
inline glm::vec3 voxelGradient(const Get& get, const Dims& d, int i, int j, int k) {
  const int im = i > 0 ? i - 1 : 0, ip = i < d.x - 1 ? i + 1 : i;
  const int jm = j > 0 ? j - 1 : 0, jp = j < d.y - 1 ? j + 1 : j;
  const int km = k > 0 ? k - 1 : 0, kp = k < d.z - 1 ? k + 1 : k;
  return {0.5f * (get(d.linear(ip, j, k)) - get(d.linear(im, j, k))),
          0.5f * (get(d.linear(i, jp, k)) - get(d.linear(i, jm, k))),
          0.5f * (get(d.linear(i, j, kp)) - get(d.linear(i, j, km)))};
}

// Index-space gradients to world space: the inverse transpose of worldFromIndex's linear part.
glm::mat3 gradientToWorld(const glm::dmat4& worldFromIndex);

// Unit normals coded in 16 bits: octahedral coordinates, 8 bits each in 0..254; kFlatNormal for
// a zero gradient.
inline constexpr std::uint16_t kFlatNormal = 0xFFFF;
std::uint16_t encodeNormal(const glm::vec3& g);
glm::vec3 decodeNormal(std::uint16_t code);

// A static modality's normals, once per study: per voxel its coded world normal and, when a
// gradient opacity needs it, its gradient magnitude in fixed point (`magnitudeUnit` per step).
struct GradientVolume {
  Dims dims;
  std::vector<std::uint16_t> normal;
  std::vector<std::uint16_t> magnitude;  // empty: not kept
  float magnitudeUnit = 1.0f;
  static std::shared_ptr<const GradientVolume> of(const Volume& v, bool magnitudes, int threads = 0);
};

// A modality's shading and gradient opacity in one view, as every caster applies them to a
// classified sample.
class SampleShader {
 public:
  // `gradients`: a static modality's (nullptr: from the frame's values); `forward`: the camera's
  // forward axis, world.
  SampleShader(const TransferFunction& tf, const glm::dmat4& worldFromIndex,
               std::shared_ptr<const GradientVolume> gradients, const glm::dvec3& forward);

  // The classified sample s (premultiplied, non-zero) at located cell c of the frame's voxels
  // `data` (of `type`, grid d), lit and scaled by its gradient opacity.
  Rgba apply(Rgba s, const void* data, VoxelType type, const Dims& d, const CellPosition& c, Interpolation interp) const {
    return lean_ && interp == Interpolation::Trilinear ? applyLean(s, c) : applySlow(s, data, type, d, c, interp);
  }
  // apply() without its inline path for static normals: the general one, which the tests
  // compare that path with.
  Rgba applySlow(Rgba s, const void* data, VoxelType type, const Dims& d, const CellPosition& c, Interpolation interp) const;

 private:
  struct Lighting {
    float scale = 1.0f, specular = 0.0f;  // colour factor; specular white before opacity
    float magnitude = 0.0f;               // gradient magnitude, value units per mm
  };

  // A static modality lit without gradient opacity, trilinear: the path of the shaded MR under a
  // SPECT, inline; the same operations as applySlow's.
  Rgba applyLean(Rgba s, const CellPosition& c) const {
    const Lighting l = codesLighting(c);
    const float spec = l.specular * s.a;
    return {s.r * l.scale + spec, s.g * l.scale + spec, s.b * l.scale + spec, s.a};
  }
  // The lighting at trilinear cell c from the static normals' codes (no magnitude).
  Lighting codesLighting(const CellPosition& c) const {
    const std::uint16_t* n = gradients_->normal.data() + gradients_->dims.linear(c.i, c.j, c.k);
    const Lit* t = table_.data();
    const Lit &l000 = t[n[0]], &l100 = t[n[sx_]], &l010 = t[n[sy_]], &l110 = t[n[sx_ + sy_]];
    const Lit &l001 = t[n[sz_]], &l101 = t[n[sx_ + sz_]], &l011 = t[n[sy_ + sz_]], &l111 = t[n[sx_ + sy_ + sz_]];
    const auto lerp = [](float a, float b, float w) { return a + w * (b - a); };
    const float x00s = lerp(l000.scale, l100.scale, c.wx), x00p = lerp(l000.specular, l100.specular, c.wx);
    const float x10s = lerp(l010.scale, l110.scale, c.wx), x10p = lerp(l010.specular, l110.specular, c.wx);
    const float x01s = lerp(l001.scale, l101.scale, c.wx), x01p = lerp(l001.specular, l101.specular, c.wx);
    const float x11s = lerp(l011.scale, l111.scale, c.wx), x11p = lerp(l011.specular, l111.specular, c.wx);
    return {lerp(lerp(x00s, x10s, c.wy), lerp(x01s, x11s, c.wy), c.wz),
            lerp(lerp(x00p, x10p, c.wy), lerp(x01p, x11p, c.wy), c.wz), 0.0f};
  }
  Lighting lightNormal(const glm::vec3& n, bool flat) const;
  template <class Corner>
  Lighting interpolate(const Corner& corner, const CellPosition& c, Interpolation interp) const;
  Lighting fromCodes(const CellPosition& c, Interpolation interp) const;
  template <class T>
  Lighting fromValues(const T* v, const Dims& d, const CellPosition& c, Interpolation interp) const;
  float gradientOpacity(float magnitude) const;

  static constexpr int kSpecularEntries = 1024;
  glm::mat3 toWorld_;
  bool shaded_ = false, headlight_ = true;
  glm::vec3 view_{0.0f}, light_{0.0f}, half_{0.0f};  // world, unit: towards the viewer, the light
  float ambient_ = 0, diffuse_ = 0;
  std::vector<float> specular_;             // specular * x^shininess at x = i / kSpecularEntries
  std::vector<float> gopValue_, gopScale_;  // gradient opacity points; empty: none
  std::shared_ptr<const GradientVolume> gradients_;
  struct Lit {
    float scale, specular;
  };
  std::vector<Lit> table_;  // static: the lighting of every normal code in this view (512 KB)
  bool lean_ = false;        // applyLean serves: static normals, shaded, no gradient opacity
  // Static normals: a cell's +1 corners' strides in their grid (0 on an axis of one voxel).
  std::size_t sx_ = 0, sy_ = 0, sz_ = 0;
};

}  // namespace tvcast
