#include <gtest/gtest.h>

#include <glm/gtc/matrix_transform.hpp>

#include <bit>
#include <cmath>
#include <optional>
#include <random>

#include "classify/classifier.h"
#include "render/renderer_factory.h"
#include "render/sample_shader.h"

using namespace tvcast;

namespace {

// A ramp along index axis x on a rotated, anisotropic grid: every voxel's gradient points along
// the grid's x axis in the world (the inverse transpose of worldFromIndex), 11^3 voxels.
struct Ramp {
  glm::dmat3 axes;
  Sequence sequence;
  TransferFunction tf;
};

Ramp makeRamp(double alpha) {
  const glm::dmat3 axes(glm::rotate(glm::dmat4(1.0), 0.7, glm::normalize(glm::dvec3(0.3, -1.0, 0.5))));
  const glm::dvec3 spacing(2.0, 1.0, 0.5);
  const Dims d{11, 11, 11};
  Volume v(d, VoxelType::UInt8, makeWorldFromIndex(spacing, glm::dvec3(-10.0, -5.0, -2.5), axes));
  for (int k = 0; k < d.z; ++k)
    for (int j = 0; j < d.y; ++j)
      for (int i = 0; i < d.x; ++i) v.set(d.linear(i, j, k), 40 + 20 * i);
  Ramp r{axes, Sequence::fromFrames("ramp", {v}), TransferFunction()};
  r.tf.colors = {{0, glm::dvec3(0.8, 0.6, 0.4)}, {255, glm::dvec3(0.8, 0.6, 0.4)}};
  r.tf.opacity = {{0, alpha}, {255, alpha}};
  r.tf.emptyThreshold = 1;
  return r;
}

// An orthographic view along `direction` (world) through the grid's centre, 8 x 8 pixels.
Camera viewAlong(const Ramp& r, const glm::dvec3& direction) {
  Camera c;
  c.center = glm::dvec3(r.sequence.worldFromIndex() * glm::dvec4(5, 5, 5, 1));
  c.eye = c.center - 60.0 * glm::normalize(direction);
  c.up = std::abs(glm::normalize(direction).z) < 0.9 ? glm::dvec3(0, 0, 1) : glm::dvec3(1, 0, 0);
  c.projection = Projection::Orthographic;
  c.orthoHeight_mm = 2.0;
  c.width = c.height = 8;
  return c;
}

std::vector<Image> render(const ModalityData& data, const Camera& cam, Method m, RenderSettings rs = {}) {
  rs.method = m;
  rs.step_mm = 0.25;
  rs.maxOpacity = 1.0f;
  auto r = makeRenderer(data, cam, rs);
  r->preprocess();
  std::vector<Image> out;
  r->render(0, data.trl->frames() - 1, [&](int, const Image& im, const FrameStats&) { out.push_back(im); });
  return out;
}

}  // namespace

// Constant premultiplied samples of colour c lit by factor L composite to colour c * L per unit
// of opacity: the pixel's colour over its opacity is the lighting, whatever the ray's length.
TEST(Shading, APlaneLitRampHasTheBlinnPhongColour) {
  Ramp r = makeRamp(0.3);
  TransferFunction::Shading sh;
  sh.ambient = 0.2;
  sh.diffuse = 0.5;
  sh.specular = 0.4;
  sh.shininess = 8;
  const glm::dvec3 normal = r.axes[0];  // the ramp's gradient in the world
  struct Case {
    std::optional<glm::dvec3> light;
    double ndl, ndh;
  };
  // A light 60 degrees off the normal, in the plane of the normal and the grid's y axis.
  const glm::dvec3 off = 0.5 * normal + std::sqrt(0.75) * r.axes[1];
  const Case cases[] = {{std::nullopt, 1.0, 1.0}, {off, 0.5, std::cos(glm::radians(30.0))}};
  for (const Case& c : cases) {
    sh.light = c.light;
    r.tf.shading = sh;
    const ModalityData data = makeModalityData(r.sequence, r.tf);
    // Two-sided: at the eye, either face is lit; a given light lights the face it is on. The
    // normals are coded to within a degree (NormalCodesRoundTrip).
    const double tolerance = c.light ? 1.2e-2 : 2e-3;
    for (const glm::dvec3 dir : c.light ? std::vector{-normal} : std::vector{-normal, normal}) {
      const Image im = render(data, viewAlong(r, dir), Method::BfSl1).front();
      const Rgba p = im.at(4, 4);
      ASSERT_GT(p.a, 0.5f);
      const double lit = sh.ambient + sh.diffuse * c.ndl, spec = sh.specular * std::pow(c.ndh, sh.shininess);
      EXPECT_NEAR(p.r / p.a, 0.8 * lit + spec, tolerance) << "light " << (c.light ? "given" : "at the eye");
      EXPECT_NEAR(p.g / p.a, 0.6 * lit + spec, tolerance);
      EXPECT_NEAR(p.b / p.a, 0.4 * lit + spec, tolerance);
      for (Method m : {Method::CohSl3, Method::Simul}) EXPECT_TRUE(render(data, viewAlong(r, dir), m).front() == im);
    }
  }
}

TEST(Shading, GradientOpacityScalesBySlope) {
  Ramp r = makeRamp(0.3);
  const ModalityData plain = makeModalityData(r.sequence, r.tf);
  // The ramp's slope: 20 values per voxel of 2 mm along the grid's x axis, 10 per mm.
  r.tf.gradientOpacity = {{0.0, 0.0}, {20.0, 1.0}};  // half opacity at a slope of 10
  const ModalityData scaled = makeModalityData(r.sequence, r.tf);
  r.tf.gradientOpacity = {{0.0, 0.0}, {5.0, 1.0}};   // full opacity
  const ModalityData full = makeModalityData(r.sequence, r.tf);
  const Camera cam = viewAlong(r, r.axes[2]);
  const Rgba a = render(plain, cam, Method::BfSl1).front().at(4, 4);
  const Rgba b = render(scaled, cam, Method::BfSl1).front().at(4, 4);
  const Rgba c = render(full, cam, Method::BfSl1).front().at(4, 4);
  EXPECT_TRUE(a == c);
  // Every sample's opacity is halved: with a0 = 1 - 0.7^0.25 per sample (0.3 per mm, 0.25 mm
  // steps) and N samples, log(1 - b) / log(1 - a) = log(1 - a0 / 2) / log(1 - a0).
  const double a0 = 1.0 - std::pow(0.7, 0.25);
  ASSERT_GT(a.a, 0.1f);
  EXPECT_NEAR(std::log(1.0 - double(b.a)) / std::log(1.0 - double(a.a)), std::log(1.0 - a0 / 2) / std::log(1.0 - a0), 1e-3);
}

TEST(Shading, NormalCodesRoundTrip) {
  for (int i = 0; i < 2000; ++i) {
    const double a = i * 2.399963, z = 1.0 - 2.0 * (i + 0.5) / 2000.0;
    const glm::vec3 n(float(std::sqrt(1 - z * z) * std::cos(a)), float(std::sqrt(1 - z * z) * std::sin(a)), float(z));
    const glm::vec3 back = decodeNormal(encodeNormal(n * 7.5f));
    EXPECT_GT(glm::dot(back, n), std::cos(glm::radians(1.0f))) << i;
  }
  EXPECT_EQ(encodeNormal(glm::vec3(0.0f)), kFlatNormal);
  EXPECT_EQ(decodeNormal(kFlatNormal), glm::vec3(0.0f));
}

// MIP: the colour of the largest classified value on the ray, with the transfer function's
// opacity per unit (not corrected for the step); values not classified (empty or outside the
// selection) never count, however large.
TEST(Mip, APixelShowsTheColourOfItsMaximum) {
  const Dims d{9, 9, 9};
  Volume v(d, VoxelType::UInt8);
  for (std::size_t n = 0; n < d.count(); ++n) v.set(n, 60);
  v.set(d.linear(4, 4, 4), 180);  // the maximum on the central ray
  v.set(d.linear(4, 4, 6), 250);  // larger, but outside the selection
  v.set(d.linear(2, 4, 4), 120);
  TransferFunction tf;
  tf.colormap = "hot";
  tf.colormapRange = {0, 255};
  tf.opacity = {{0, 0.1}, {255, 0.9}};
  tf.emptyThreshold = 50;
  tf.selection = {{50, 200}};
  const ModalityData data = makeModalityData(Sequence::fromFrames("mip", {v}), tf);
  Camera cam;
  cam.center = glm::dvec3(4, 4, 4);
  cam.eye = glm::dvec3(4, 4, -50);
  cam.up = glm::dvec3(0, 1, 0);
  cam.projection = Projection::Orthographic;
  cam.orthoHeight_mm = 9;
  cam.width = cam.height = 9;  // one pixel per voxel column
  RenderSettings rs;
  rs.compositing = Compositing::Mip;
  rs.interpolation = Interpolation::Nearest;
  rs.jitter = false;
  const Classifier unit(tf, tf.opacityUnit_mm, {0, 255}, 256);
  const std::vector<Image> ref = render(data, cam, Method::BfSl1, rs);
  // Pixel x = 8 - i looks down column i (the camera's right is -x seen from below).
  const auto pixelOf = [&](int i, int j) {
    for (int x = 0; x < 9; ++x)
      for (int y = 0; y < 9; ++y) {
        const Ray ray = cam.ray(x, y);
        if (std::lround(ray.origin.x) == i && std::lround(ray.origin.y) == j) return ref.front().at(x, y);
      }
    return Rgba{-1, -1, -1, -1};
  };
  EXPECT_TRUE(pixelOf(4, 4) == unit.classify(180.0f));
  EXPECT_TRUE(pixelOf(2, 4) == unit.classify(120.0f));
  EXPECT_TRUE(pixelOf(0, 0) == unit.classify(60.0f));
  for (Method m : {Method::BfSl2, Method::CohSl1, Method::CohSl2, Method::CohSl3, Method::Simul})
    EXPECT_TRUE(render(data, cam, m, rs) == ref) << toString(m);
}

TEST(Mip, OrderKeysKeepTheOrderOfValues) {
  const float values[] = {-INFINITY, -1e30f, -2.5f, -1e-40f, -0.0f, 0.0f, 1e-40f, 1.0f, 3.0e38f, INFINITY};
  for (std::size_t a = 0; a < std::size(values); ++a) {
    EXPECT_GT(mipKey(values[a]), 0u);
    EXPECT_EQ(std::bit_cast<std::uint32_t>(mipValueOfKey(mipKey(values[a]))), std::bit_cast<std::uint32_t>(values[a]));
    for (std::size_t b = a + 1; b < std::size(values); ++b)
      if (values[a] < values[b]) EXPECT_LT(mipKey(values[a]), mipKey(values[b]));
  }
  Rgba acc;
  float v = 0;
  EXPECT_FALSE(mipMaximum(acc, 2, v));
  mipTake(acc, 2, -3.0f);
  mipTake(acc, 2, -7.0f);
  ASSERT_TRUE(mipMaximum(acc, 2, v));
  EXPECT_EQ(v, -3.0f);
  EXPECT_FALSE(mipMaximum(acc, 1, v));
}

TEST(Shading, TheInlinePathForStaticNormalsGivesTheGeneralPathsBits) {
  std::mt19937 rng(23);
  auto uni = [&](double a, double b) { return std::uniform_real_distribution<double>(a, b)(rng); };
  for (int n = 0; n < 20; ++n) {
    const Dims d{int(uni(1, 9)), int(uni(1, 9)), int(uni(1, 9))};
    Volume v(d, VoxelType::UInt8, makeWorldFromIndex(glm::dvec3(uni(0.5, 2), uni(0.5, 2), uni(0.5, 2)), glm::dvec3(0.0)));
    for (std::size_t i = 0; i < d.count(); ++i) v.set(i, uni(0, 255));
    TransferFunction tf;
    TransferFunction::Shading sh;
    sh.ambient = uni(0, 0.5);
    sh.diffuse = uni(0.2, 1);
    sh.specular = uni(0, 0.8);
    sh.shininess = uni(1, 60);
    if (n % 2) sh.light = glm::normalize(glm::dvec3(uni(-1, 1), uni(-1, 1), uni(-1, 1)) + 1e-3);
    tf.shading = sh;
    const SampleShader shader(tf, v.worldFromIndex(), GradientVolume::of(v, false),
                              glm::normalize(glm::dvec3(uni(-1, 1), uni(-1, 1), uni(-1, 1)) + 1e-3));
    for (int q = 0; q < 500; ++q) {
      const glm::vec3 p(float(uni(-1, d.x)), float(uni(-1, d.y)), float(uni(-1, d.z)));
      const CellPosition c = locate(d, p);
      const float a = float(uni(0.01, 1));
      const Rgba s{float(uni(0, 1)) * a, float(uni(0, 1)) * a, float(uni(0, 1)) * a, a};
      const Rgba fast = shader.apply(s, v.data<std::uint8_t>(), v.type(), d, c, Interpolation::Trilinear);
      const Rgba slow = shader.applySlow(s, v.data<std::uint8_t>(), v.type(), d, c, Interpolation::Trilinear);
      ASSERT_TRUE(std::bit_cast<std::uint32_t>(fast.r) == std::bit_cast<std::uint32_t>(slow.r) &&
                  std::bit_cast<std::uint32_t>(fast.g) == std::bit_cast<std::uint32_t>(slow.g) &&
                  std::bit_cast<std::uint32_t>(fast.b) == std::bit_cast<std::uint32_t>(slow.b) &&
                  std::bit_cast<std::uint32_t>(fast.a) == std::bit_cast<std::uint32_t>(slow.a))
          << "case " << n << " sample " << q;
    }
  }
}
