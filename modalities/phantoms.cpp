#include "phantoms.h"

#include <algorithm>
#include <cmath>
#include <stdexcept>

namespace tvcast {

namespace {
GridLayout centredLayout(int n) {
  const double o = -0.5 * (n - 1);
  return {Dims{n, n, n}, VoxelType::UInt8, makeWorldFromIndex(glm::dvec3(1.0), glm::dvec3(o))};
}

void check(const char* what, int size, int frames) {
  if (size < 2 || size > kMaxPhantomSize)
    throw std::invalid_argument(std::string(what) + ": size must be in [2, " + std::to_string(kMaxPhantomSize) + "]");
  if (frames < 1 || frames > kMaxPhantomFrames)
    throw std::invalid_argument(std::string(what) + ": frames must be in [1, " + std::to_string(kMaxPhantomFrames) + "]");
}

// Fire-like values in [1, 255] at index position (x, y, z) of an n-cube and time step t.
double fireValue(double x, double y, double z, double r, double t, int n) {
  const double s = 100.0 / n;  // the pattern scales with the volume
  const double a = std::sin(0.23 * s * x + 1.3 * t) * std::sin(0.19 * s * y - 0.9 * t);
  const double b = std::sin(0.17 * s * z + 0.7 * t + 0.11 * s * r);
  return std::clamp(128.0 + 70.0 * a + 55.0 * b, 1.0, 255.0);
}
}  // namespace

Sequence makeFireball(int n, int frames) {
  check("fireball", n, frames);
  const GridLayout layout = centredLayout(n);
  auto reader = [n, frames](int t) {
    Volume v(Dims{n, n, n}, VoxelType::UInt8);
    const double c = 0.5 * (n - 1), R = 0.5 * n;
    std::uint8_t* p = v.data<std::uint8_t>();
    for (int k = 0; k < n; ++k)
      for (int j = 0; j < n; ++j)
        for (int i = 0; i < n; ++i, ++p) {
          const double x = i - c, y = j - c, z = k - c;
          const double r = std::sqrt(x * x + y * y + z * z);
          if (r > R) continue;
          const int frozenAt = int(std::ceil((frames - 1) * (1.0 - r / R)));
          *p = std::uint8_t(std::lround(fireValue(x, y, z, r, std::min(t, frozenAt), n)));
        }
    return v;
  };
  Sequence s("fireball", layout, uniformTiming(frames), reader);
  s.setValueRange({0.0, 255.0});
  return s;
}

Sequence makeMovingball(int n, int frames) {
  check("movingball", n, frames);
  const GridLayout layout = centredLayout(n);
  auto reader = [n, frames](int t) {
    Volume v(Dims{n, n, n}, VoxelType::UInt8);
    const double rb = 0.15 * n;
    const double u = frames > 1 ? double(t) / (frames - 1) : 0.5;
    const glm::dvec3 from(0.2 * n, 0.25 * n, 0.45 * n), to(0.8 * n, 0.7 * n, 0.55 * n);
    // Whole-voxel moves: the ball's voxels are the same values, translated.
    const glm::dvec3 centre = glm::round(from + (to - from) * u);
    const glm::ivec3 lo = glm::max(glm::ivec3(glm::floor(centre - rb)), glm::ivec3(0));
    const glm::ivec3 hi = glm::min(glm::ivec3(glm::ceil(centre + rb)), glm::ivec3(n - 1));
    for (int k = lo.z; k <= hi.z; ++k)
      for (int j = lo.y; j <= hi.y; ++j)
        for (int i = lo.x; i <= hi.x; ++i) {
          const double d = glm::length(glm::dvec3(i, j, k) - centre) / rb;
          if (d <= 1.0) v.set(i, j, k, 255.0 - 155.0 * d);
        }
    return v;
  };
  Sequence s("movingball", layout, uniformTiming(frames), reader);
  s.setValueRange({0.0, 255.0});
  return s;
}

std::vector<Sequence> makeMultiball(int n, int frames) { return {makeFireball(n, frames), makeMovingball(n, frames)}; }

Sequence makeNoise(const Dims& d, int frames, double change, double empty, std::uint32_t seed,
                   const glm::dvec3& spacing) {
  for (int n : {d.x, d.y, d.z})
    if (n < 1 || n > kMaxPhantomSize)
      throw std::invalid_argument("noise: every dimension must be in [1, " + std::to_string(kMaxPhantomSize) + "]");
  check("noise", 2, frames);
  if (!(change >= 0 && change <= 1) || !(empty >= 0 && empty <= 1))
    throw std::invalid_argument("noise: change and empty must be in [0, 1]");
  const glm::dvec3 origin = -0.5 * glm::dvec3(d.x - 1, d.y - 1, d.z - 1) * spacing;
  const GridLayout layout{d, VoxelType::UInt8, makeWorldFromIndex(spacing, origin)};
  // Frame t is made by replaying the generator from frame 0: any frame can be read, in any order.
  auto reader = [d, change, empty, seed](int t) {
    Volume v(d, VoxelType::UInt8);
    std::uint8_t* p = v.data<std::uint8_t>();
    std::uint64_t state = 0x9E3779B97F4A7C15ull ^ seed;
    auto next = [&state]() {  // splitmix64
      std::uint64_t z = (state += 0x9E3779B97F4A7C15ull);
      z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
      z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
      return z ^ (z >> 31);
    };
    auto uniform = [&next]() { return double(next() >> 11) * (1.0 / 9007199254740992.0); };
    auto draw = [&]() { return uniform() < empty ? std::uint8_t(0) : std::uint8_t(1 + next() % 255); };
    const std::size_t n = d.count();
    for (std::size_t i = 0; i < n; ++i) p[i] = draw();
    for (int f = 1; f <= t; ++f)
      for (std::size_t i = 0; i < n; ++i)
        if (uniform() < change) p[i] = draw();
    return v;
  };
  return Sequence("noise", layout, uniformTiming(frames), reader);
}

}  // namespace tvcast
