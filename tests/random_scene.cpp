#include "random_scene.h"

#include <glm/gtc/matrix_transform.hpp>

#include "render/index_ray.h"

namespace tvcast::scenes {

namespace {

// Uniform draws from one generator; every helper below draws in a fixed order, so a seed always
// makes the same scene.
struct Draw {
  std::mt19937& rng;
  double uni(double a, double b) { return std::uniform_real_distribution<double>(a, b)(rng); }
  int pick(int a, int b) { return std::uniform_int_distribution<int>(a, b)(rng); }
};

// The camera: outside looking at the volume, inside it, or orthographic along an index axis with
// its rays on voxel boundaries.
Camera randomCamera(Draw& r, const Dims& d, const glm::dmat4& worldFromIndex, const glm::dmat3& dir,
                    const glm::dvec3& spacing) {
  Camera c;
  const glm::dvec3 centre(worldFromIndex * glm::dvec4((d.x - 1) / 2.0, (d.y - 1) / 2.0, (d.z - 1) / 2.0, 1.0));
  const double radius = glm::length(glm::dvec3(d.x, d.y, d.z) * spacing);
  c.width = r.pick(4, 24);
  c.height = r.pick(4, 24);
  c.center = centre + glm::dvec3(r.uni(-1, 1), r.uni(-1, 1), r.uni(-1, 1));
  const int mode = r.pick(0, 3);
  if (mode == 0) {  // inside the volume
    c.eye = centre + glm::dvec3(r.uni(-0.2, 0.2), r.uni(-0.2, 0.2), r.uni(-0.2, 0.2)) * radius;
    c.fovY_deg = r.uni(40, 120);
  } else if (mode == 1) {  // orthographic along an index axis, rays on voxel boundaries
    c.projection = Projection::Orthographic;
    const int axis = r.pick(0, 2);
    glm::dvec3 a(0.0);
    a[axis] = 1.0;
    const glm::dvec3 w = dir * a;
    c.center = glm::dvec3(worldFromIndex * glm::dvec4(0.5 * (d.x - 1) + 0.5, 0.5 * (d.y - 1) + 0.5, 0.5 * (d.z - 1) + 0.5, 1));
    c.eye = c.center - w * radius * 2.0;
    c.up = dir * glm::dvec3(axis == 2 ? 1 : 0, 0, axis == 2 ? 0 : 1);
    c.orthoHeight_mm = radius * r.uni(0.3, 1.5);
  } else {
    const glm::dvec3 dirv = glm::normalize(glm::dvec3(r.uni(-1, 1), r.uni(-1, 1), r.uni(-1, 1)) + 1e-3);
    c.eye = centre + dirv * radius * r.uni(1.2, 3.0);
    c.projection = r.pick(0, 1) ? Projection::Perspective : Projection::Orthographic;
    c.fovY_deg = r.uni(20, 60);
    c.orthoHeight_mm = radius * r.uni(0.5, 2.0);
  }
  if (glm::length(glm::cross(c.center - c.eye, c.up)) < 1e-6) c.up = {1, 0, 0};
  return c;
}

}  // namespace

RandomScene makeRandomScene(unsigned seed, int fixedFrames) {
  std::mt19937 rng(seed);
  Draw r{rng};
  auto uni = [&](double a, double b) { return r.uni(a, b); };
  auto pick = [&](int a, int b) { return r.pick(a, b); };
  const Dims d{pick(1, 9), pick(1, 9), pick(1, 9)};
  const int randomFrames = pick(1, 6);
  const int frames = fixedFrames > 0 ? fixedFrames : randomFrames;
  const VoxelType type = std::array{VoxelType::UInt8, VoxelType::UInt16, VoxelType::Float32}[std::size_t(pick(0, 2))];
  const double vmax = type == VoxelType::UInt8 ? 255 : type == VoxelType::UInt16 ? 4000 : 10.0;

  // Geometry: anisotropic spacing, a random rotation, an offset.
  const glm::dvec3 spacing(uni(0.4, 3.0), uni(0.4, 3.0), uni(0.4, 3.0));
  glm::dmat4 rot(1.0);
  if (pick(0, 3) > 0) rot = glm::rotate(glm::dmat4(1.0), uni(0, 6.283), glm::normalize(glm::dvec3(uni(-1, 1), uni(-1, 1), uni(-1, 1)) + 1e-3));
  const glm::dmat3 dir(rot);
  const glm::dvec3 origin(uni(-10, 10), uni(-10, 10), uni(-10, 10));
  const glm::dmat4 worldFromIndex = makeWorldFromIndex(spacing, origin, dir);

  // Values: empty background, structures below/inside/above the selection, random changes.
  const double thr = vmax * uni(0.05, 0.3);
  const double selLo = vmax * uni(0.3, 0.6), selHi = selLo + vmax * uni(0.05, 0.3);
  auto value = [&]() {
    switch (pick(0, 4)) {
      case 0: return uni(0, thr);                  // empty
      case 1: return uni(thr, selLo);              // non-empty, not selected
      case 2: return uni(selLo, selHi);            // selected
      case 3: return uni(selHi, vmax);             // above the selection
      default: return pick(0, 1) ? thr : selLo;    // exactly on a bound
    }
  };
  std::vector<Volume> vols;
  Volume v(d, type, worldFromIndex);
  const double emptyShare = uni(0.2, 0.9);
  for (std::size_t n = 0; n < d.count(); ++n) v.set(n, uni(0, 1) < emptyShare ? uni(0, thr) : value());
  vols.push_back(v);
  const double changeRate = uni(0.0, 0.6);
  for (int f = 1; f < frames; ++f) {
    for (std::size_t n = 0; n < d.count(); ++n)
      if (uni(0, 1) < changeRate) v.set(n, uni(0, 1) < emptyShare ? uni(0, thr) : value());
    vols.push_back(v);
  }

  RandomScene s{Sequence::fromFrames("random", std::move(vols)), {}, {}, {}};
  s.tf.emptyThreshold = thr;
  s.tf.colormap = pick(0, 1) ? "hot" : "rainbow";
  s.tf.colormapRange = {0, vmax};
  s.tf.opacity = {{thr, uni(0, 0.3)}, {selLo, uni(0, 1)}, {vmax * uni(0.6, 0.9), uni(0, 1)}, {vmax, uni(0, 1)}};
  if (pick(0, 3) > 0) s.tf.selection = {{selLo, selHi}};
  if (pick(0, 3) == 0) s.tf.selection.push_back({selHi + vmax * 0.1, vmax});

  s.camera = randomCamera(r, d, worldFromIndex, dir, spacing);
  s.settings.step_mm = uni(0.2, 2.0) * std::min({spacing.x, spacing.y, spacing.z});
  s.settings.maxOpacity = float(uni(0.3, 1.0));
  s.settings.interpolation = pick(0, 3) ? Interpolation::Trilinear : Interpolation::Nearest;
  s.settings.threads = pick(1, 3);
  s.settings.tileSize = pick(3, 16);
  s.settings.jitter = seed % 4 != 0;  // both lattices, without changing the scenes' draws
  // Shading, gradient opacity and MIP, from a generator of their own (the scenes' draws stay).
  std::mt19937 lookRng(seed * 2654435761u + 17u);
  Draw look{lookRng};
  if (seed % 5 == 1 || seed % 5 == 2) {
    TransferFunction::Shading sh;
    sh.ambient = look.uni(0.0, 0.5);
    sh.diffuse = look.uni(0.2, 1.0);
    sh.specular = look.uni(0.0, 0.8);
    sh.shininess = look.uni(1.0, 60.0);
    if (look.pick(0, 1)) sh.light = glm::normalize(glm::dvec3(look.uni(-1, 1), look.uni(-1, 1), look.uni(-1, 1)) + 1e-3);
    s.tf.shading = sh;
  }
  if (seed % 5 == 2 || seed % 11 == 4) {
    const double g = vmax / std::min({spacing.x, spacing.y, spacing.z});  // a large gradient, value units per mm
    s.tf.gradientOpacity = {{g * look.uni(0.0, 0.1), look.uni(0.0, 0.5)}, {g * look.uni(0.1, 0.5), 1.0}};
  }
  if (seed % 7 == 3) s.settings.compositing = Compositing::Mip;
  return s;
}


TransferFunction fireballTf() {
  TransferFunction tf;
  tf.colormap = "hot";
  tf.emptyThreshold = 1;
  tf.opacity = {{1, 0.0}, {60, 0.05}, {140, 0.25}, {255, 0.9}};
  tf.selection = {{60, 255}};
  return tf;
}

Camera obliqueCamera(double distance, int size) {
  Camera c;
  c.eye = glm::dvec3(0.55, -1.0, 0.45) * distance;
  c.center = glm::dvec3(0.0);
  c.width = c.height = size;
  return c;
}

// A random region around a point: planes, boxes and an atlas of random labels (nearest or
// smooth), combined.
Region randomRegion(std::mt19937& rng, const glm::dvec3& centre, double radius, int depth) {
  auto uni = [&](double a, double b) { return std::uniform_real_distribution<double>(a, b)(rng); };
  auto pick = [&](int a, int b) { return std::uniform_int_distribution<int>(a, b)(rng); };
  auto near = [&]() { return centre + glm::dvec3(uni(-1, 1), uni(-1, 1), uni(-1, 1)) * radius * 0.5; };
  auto direction = [&]() { return glm::normalize(glm::dvec3(uni(-1, 1), uni(-1, 1), uni(-1, 1)) + 1e-3); };
  switch (depth < 2 ? pick(0, 5) : pick(0, 2)) {
    case 0: return Region::plane(near(), direction());
    case 1: {
      const glm::dvec3 a = direction(), b = glm::normalize(glm::cross(a, direction()));
      return Region::box(near(), glm::dvec3(uni(0.2, 1.5), uni(0.2, 1.5), uni(0.2, 1.5)) * radius, glm::dmat3(a, b, glm::cross(a, b)));
    }
    case 2: {
      const double s = uni(0.5, 3.0);
      auto atlas = std::make_shared<Volume>(Dims{pick(2, 8), pick(2, 8), pick(2, 8)}, VoxelType::UInt8,
                                            makeWorldFromIndex({s, s, s}, centre - glm::dvec3(radius)));
      for (std::size_t v = 0; v < atlas->dims().count(); ++v) atlas->set(v, pick(0, 3));
      return Region::labels(*atlas, {1, 3}, pick(0, 1) == 1);
    }
    case 3: return Region::combine(Region::Kind::Complement, {randomRegion(rng, centre, radius, depth + 1)});
    case 4:
      return Region::combine(Region::Kind::Union,
                             {randomRegion(rng, centre, radius, depth + 1), randomRegion(rng, centre, radius, depth + 1)});
    default:
      return Region::combine(Region::Kind::Intersection,
                             {randomRegion(rng, centre, radius, depth + 1), randomRegion(rng, centre, radius, depth + 1)});
  }
}

}  // namespace tvcast::scenes
