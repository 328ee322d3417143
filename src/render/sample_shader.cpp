#include "render/sample_shader.h"

#include <algorithm>
#include <cmath>

#include "core/parallel.h"

namespace tvcast {

glm::mat3 gradientToWorld(const glm::dmat4& worldFromIndex) {
  return glm::mat3(glm::transpose(glm::inverse(glm::dmat3(worldFromIndex))));
}

std::uint16_t encodeNormal(const glm::vec3& g) {
  const float l1 = std::abs(g.x) + std::abs(g.y) + std::abs(g.z);
  if (!(l1 > 0.0f) || !std::isfinite(l1)) return kFlatNormal;
  float u = g.x / l1, v = g.y / l1;
  if (g.z < 0.0f) {
    const float fu = (1.0f - std::abs(v)) * (u < 0.0f ? -1.0f : 1.0f);
    const float fv = (1.0f - std::abs(u)) * (v < 0.0f ? -1.0f : 1.0f);
    u = fu;
    v = fv;
  }
  const auto q = [](float x) { return std::uint16_t(std::clamp(std::lround((x + 1.0f) * 127.0f), 0L, 254L)); };
  return std::uint16_t(q(u) << 8 | q(v));
}

glm::vec3 decodeNormal(std::uint16_t code) {
  if (code == kFlatNormal) return glm::vec3(0.0f);
  const float u = float(code >> 8) / 127.0f - 1.0f, v = float(code & 0xFF) / 127.0f - 1.0f;
  glm::vec3 n(u, v, 1.0f - std::abs(u) - std::abs(v));
  if (n.z < 0.0f) {
    n.x = (1.0f - std::abs(v)) * (u < 0.0f ? -1.0f : 1.0f);
    n.y = (1.0f - std::abs(u)) * (v < 0.0f ? -1.0f : 1.0f);
  }
  return glm::normalize(n);
}

std::shared_ptr<const GradientVolume> GradientVolume::of(const Volume& v, bool magnitudes, int threads) {
  auto g = std::make_shared<GradientVolume>();
  const Dims d = v.dims();
  g->dims = d;
  const glm::mat3 toWorld = gradientToWorld(v.worldFromIndex());
  // The magnitudes' unit from a bound: |g_index| <= sqrt(3) * range / 2 (each component at most
  // half the value range) and |g_world| <= |toWorld|_F * |g_index|.
  const ValueRange r = v.valueRange();
  const float frobenius = std::sqrt(glm::dot(toWorld[0], toWorld[0]) + glm::dot(toWorld[1], toWorld[1]) +
                                    glm::dot(toWorld[2], toWorld[2]));
  const float bound = float(0.5 * (r.hi - r.lo)) * std::sqrt(3.0f) * frobenius;
  g->magnitudeUnit = bound > 0.0f && std::isfinite(bound) ? bound / 65535.0f : 1.0f;
  const float inv = 1.0f / g->magnitudeUnit;
  g->normal.resize(d.count());
  if (magnitudes) g->magnitude.resize(d.count());
  const auto fill = [&](const auto* x) {
    const auto get = [x](std::size_t o) { return float(x[o]); };
    forEachIndex(d.z, threads, [&](int k) {
      for (int j = 0; j < d.y; ++j)
        for (int i = 0; i < d.x; ++i) {
          const glm::vec3 w = toWorld * voxelGradient(get, d, i, j, k);
          const std::size_t o = d.linear(i, j, k);
          g->normal[o] = encodeNormal(w);
          if (magnitudes)
            g->magnitude[o] = std::uint16_t(std::clamp(std::lround(glm::length(w) * inv), 0L, 65535L));
        }
    });
  };
  switch (v.type()) {
    case VoxelType::UInt8: fill(v.data<std::uint8_t>()); break;
    case VoxelType::UInt16: fill(v.data<std::uint16_t>()); break;
    case VoxelType::Float32: fill(v.data<float>()); break;
  }
  return g;
}

SampleShader::SampleShader(const TransferFunction& tf, const glm::dmat4& worldFromIndex,
                           std::shared_ptr<const GradientVolume> gradients, const glm::dvec3& forward)
    : toWorld_(gradientToWorld(worldFromIndex)), gradients_(std::move(gradients)) {
  view_ = glm::vec3(-glm::normalize(forward));
  if (tf.shading) {
    const auto& s = *tf.shading;
    shaded_ = true;
    headlight_ = !s.light;
    light_ = s.light ? glm::vec3(glm::normalize(*s.light)) : view_;
    const glm::vec3 h = light_ + view_;
    half_ = glm::length(h) > 0.0f ? glm::normalize(h) : glm::vec3(0.0f);
    ambient_ = float(s.ambient);
    diffuse_ = float(s.diffuse);
    specular_.resize(kSpecularEntries + 1);
    for (int i = 0; i <= kSpecularEntries; ++i)
      specular_[std::size_t(i)] = float(s.specular * std::pow(double(i) / kSpecularEntries, s.shininess));
  }
  for (const auto& p : tf.gradientOpacity) {
    gopValue_.push_back(float(p.value));
    gopScale_.push_back(float(p.opacity));
  }
  if (gradients_) {  // the lighting of every code in this view
    table_.resize(0x10000);
    for (std::size_t c = 0; c < table_.size(); ++c) {
      const Lighting l = lightNormal(decodeNormal(std::uint16_t(c)), c == kFlatNormal);
      table_[c] = {l.scale, l.specular};
    }
    const Dims& d = gradients_->dims;
    lean_ = shaded_ && gopValue_.empty() && gradients_->magnitude.empty();
    sx_ = d.x > 1 ? 1 : 0;
    sy_ = d.y > 1 ? std::size_t(d.x) : 0;
    sz_ = d.z > 1 ? std::size_t(d.x) * std::size_t(d.y) : 0;
  }
}

SampleShader::Lighting SampleShader::lightNormal(const glm::vec3& n, bool flat) const {
  Lighting l;
  if (!shaded_) return l;
  float ndl = 1.0f, ndh = 0.0f;  // a flat field (no gradient) is lit as facing the light
  if (!flat) {
    const float ndv = n.x * view_.x + n.y * view_.y + n.z * view_.z;
    const float side = ndv < 0.0f ? -1.0f : 1.0f;  // two-sided: the normal faces the viewer
    ndl = headlight_ ? ndv * side : std::max((n.x * light_.x + n.y * light_.y + n.z * light_.z) * side, 0.0f);
    ndh = headlight_ ? ndl : std::max((n.x * half_.x + n.y * half_.y + n.z * half_.z) * side, 0.0f);
  }
  l.scale = ambient_ + diffuse_ * ndl;
  const float u = std::min(ndh, 1.0f) * float(kSpecularEntries);
  const int i = std::min(int(u), kSpecularEntries - 1);
  const float w = u - float(i);
  l.specular = specular_[std::size_t(i)] + w * (specular_[std::size_t(i) + 1] - specular_[std::size_t(i)]);
  return l;
}

template <class Corner>
SampleShader::Lighting SampleShader::interpolate(const Corner& corner, const CellPosition& c, Interpolation interp) const {
  if (interp == Interpolation::Nearest) return corner(c.wx >= 0.5f, c.wy >= 0.5f, c.wz >= 0.5f);
  Lighting v[8];
  for (int q = 0; q < 8; ++q) v[q] = corner(q & 1, (q >> 1) & 1, q >> 2);
  const auto mix = [](const Lighting& a, const Lighting& b, float w) {
    return Lighting{a.scale + w * (b.scale - a.scale), a.specular + w * (b.specular - a.specular),
                    a.magnitude + w * (b.magnitude - a.magnitude)};
  };
  const Lighting x00 = mix(v[0], v[1], c.wx), x10 = mix(v[2], v[3], c.wx);
  const Lighting x01 = mix(v[4], v[5], c.wx), x11 = mix(v[6], v[7], c.wx);
  return mix(mix(x00, x10, c.wy), mix(x01, x11, c.wy), c.wz);
}

SampleShader::Lighting SampleShader::fromCodes(const CellPosition& c, Interpolation interp) const {
  const GradientVolume& g = *gradients_;
  const std::size_t sx = sx_, sy = sy_, sz = sz_;
  const std::size_t base = g.dims.linear(c.i, c.j, c.k);
  if (g.magnitude.empty()) {  // the lean path: lighting only
    const std::uint16_t* n = g.normal.data() + base;
    const Lit* t = table_.data();
    if (interp == Interpolation::Nearest) {
      const Lit& l = t[n[(c.wx >= 0.5f ? sx : 0) + (c.wy >= 0.5f ? sy : 0) + (c.wz >= 0.5f ? sz : 0)]];
      return {l.scale, l.specular, 0.0f};
    }
    return codesLighting(c);
  }
  return interpolate([&](int di, int dj, int dk) {
    const std::size_t o = base + (di ? sx : 0) + (dj ? sy : 0) + (dk ? sz : 0);
    const Lit& t = table_[g.normal[o]];
    return Lighting{t.scale, t.specular, float(g.magnitude[o]) * g.magnitudeUnit};
  }, c, interp);
}

template <class T>
SampleShader::Lighting SampleShader::fromValues(const T* v, const Dims& d, const CellPosition& c, Interpolation interp) const {
  const auto get = [v](std::size_t o) { return float(v[o]); };
  return interpolate([&](int di, int dj, int dk) {
    const glm::vec3 w = toWorld_ * voxelGradient(get, d, std::min(c.i + di, d.x - 1), std::min(c.j + dj, d.y - 1),
                                                 std::min(c.k + dk, d.z - 1));
    const float mag = std::sqrt(w.x * w.x + w.y * w.y + w.z * w.z);
    Lighting l = lightNormal(mag > 0.0f ? w / mag : w, !(mag > 0.0f));
    l.magnitude = mag;
    return l;
  }, c, interp);
}

float SampleShader::gradientOpacity(float mag) const {
  if (mag <= gopValue_.front()) return gopScale_.front();
  if (mag >= gopValue_.back()) return gopScale_.back();
  std::size_t i = 1;
  while (gopValue_[i] < mag) ++i;
  const float span = gopValue_[i] - gopValue_[i - 1];
  const float w = span > 0.0f ? (mag - gopValue_[i - 1]) / span : 1.0f;
  return gopScale_[i - 1] + w * (gopScale_[i] - gopScale_[i - 1]);
}

Rgba SampleShader::applySlow(Rgba s, const void* data, VoxelType type, const Dims& d, const CellPosition& c,
                             Interpolation interp) const {
  Lighting l;
  if (gradients_) {
    l = fromCodes(c, interp);
  } else {
    switch (type) {
      case VoxelType::UInt8: l = fromValues(static_cast<const std::uint8_t*>(data), d, c, interp); break;
      case VoxelType::UInt16: l = fromValues(static_cast<const std::uint16_t*>(data), d, c, interp); break;
      case VoxelType::Float32: l = fromValues(static_cast<const float*>(data), d, c, interp); break;
    }
  }
  if (shaded_) {
    const float spec = l.specular * s.a;
    s.r = s.r * l.scale + spec;
    s.g = s.g * l.scale + spec;
    s.b = s.b * l.scale + spec;
  }
  if (!gopValue_.empty()) {
    const float f = gradientOpacity(l.magnitude);
    s.r *= f;
    s.g *= f;
    s.b *= f;
    s.a *= f;
  }
  return s;
}

}  // namespace tvcast
