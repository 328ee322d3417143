#include "study.h"

#include <cmath>
#include <fstream>

#include "colormap.h"
#include "json_object.h"

namespace tvcast {

namespace fs = std::filesystem;
using nlohmann::json;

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

TransferFunction TransferFunctionSpec::over(TransferFunction tf) const {
  if (opacity) tf.opacity = *opacity;
  if (colors) tf.colors = *colors;
  if (colormap) {
    tf.colormap = *colormap;
    if (!colors) tf.colors.clear();
  }
  if (colormapRange) tf.colormapRange = *colormapRange;
  if (emptyThreshold) tf.emptyThreshold = *emptyThreshold;
  if (selection) tf.selection = *selection;
  if (opacityUnit_mm) tf.opacityUnit_mm = *opacityUnit_mm;
  return tf;
}

namespace {
constexpr double kHuge = 1e30;

std::vector<ValueRange> parseRanges(JsonObject& o, const std::string& key) {
  std::vector<ValueRange> out;
  auto rows = o.rows(key, 2);
  if (!rows) return out;
  for (std::size_t r = 0; r < rows->size(); ++r) {
    const auto& row = (*rows)[r];
    if (row[0] > row[1]) o.fail(key + "/" + std::to_string(r), "range low end is above its high end");
    out.push_back({row[0], row[1]});
  }
  return out;
}

TransferFunctionSpec parseTransferFunction(JsonObject o) {
  TransferFunctionSpec tf;
  if (auto rows = o.rows("opacity", 2)) {
    if (rows->empty()) o.fail("opacity", "needs at least one [value, opacity] point");
    std::vector<TransferFunction::OpacityPoint> pts;
    for (std::size_t r = 0; r < rows->size(); ++r) {
      const auto& row = (*rows)[r];
      if (row[1] < 0 || row[1] > 1) o.fail("opacity/" + std::to_string(r), "opacity must be in [0, 1]");
      if (r > 0 && row[0] < pts.back().value) o.fail("opacity/" + std::to_string(r), "values must be ascending");
      pts.push_back({row[0], row[1]});
    }
    tf.opacity = pts;
  }
  if (auto rows = o.rows("colors", 4)) {
    if (rows->empty()) o.fail("colors", "needs at least one [value, r, g, b] point");
    std::vector<TransferFunction::ColorPoint> pts;
    for (std::size_t r = 0; r < rows->size(); ++r) {
      const auto& row = (*rows)[r];
      for (int c = 1; c < 4; ++c)
        if (row[std::size_t(c)] < 0 || row[std::size_t(c)] > 1)
          o.fail("colors/" + std::to_string(r), "colour components must be in [0, 1]");
      if (r > 0 && row[0] < pts.back().value) o.fail("colors/" + std::to_string(r), "values must be ascending");
      pts.push_back({row[0], glm::dvec3(row[1], row[2], row[3])});
    }
    tf.colors = pts;
  }
  if (auto cm = o.choice("colormap", Colormap::names())) tf.colormap = *cm;
  if (o.has("colormap_range")) {
    const json* j = o.raw("colormap_range");
    if (!j->is_array() || j->size() != 2 || !(*j)[0].is_number() || !(*j)[1].is_number())
      o.fail("colormap_range", "expected [low, high]");
    const double lo = (*j)[0].get<double>(), hi = (*j)[1].get<double>();
    if (!(lo < hi)) o.fail("colormap_range", "low must be below high");
    tf.colormapRange = ValueRange{lo, hi};
  }
  tf.emptyThreshold = o.number("empty_threshold", -kHuge, kHuge);
  if (o.has("selection")) tf.selection = parseRanges(o, "selection");
  tf.opacityUnit_mm = o.number("opacity_unit_mm", 1e-6, 1e6);
  o.finish();
  return tf;
}

ModalitySpec parseModality(JsonObject o, std::size_t index) {
  ModalitySpec m;
  m.name = o.string("name").value_or("modality" + std::to_string(index));
  auto kind = o.choice("kind", modalityKindNames());
  if (!kind) o.fail("kind", "missing (one of MR, CT, SPECT, PET, fMRI)");
  m.kind = *parseModalityKind(*kind);
  const json* src = o.raw("source");
  if (!src) o.fail("source", "missing");
  if (!src->is_object()) o.fail("source", "expected an object");
  m.source = *src;
  m.sourcePath = o.pathOf("source");
  if (auto tf = o.object("transfer_function")) m.transferFunction = parseTransferFunction(*tf);
  o.finish();
  return m;
}

CameraSpec parseCamera(JsonObject o) {
  CameraSpec c;
  if (auto p = o.choice("projection", {"perspective", "orthographic"}))
    c.projection = *p == "perspective" ? Projection::Perspective : Projection::Orthographic;
  c.eye = o.vec3("eye");
  c.center = o.vec3("center");
  c.up = o.vec3("up");
  if (auto v = o.choice("view", {"anterior", "posterior", "left", "right", "superior", "inferior", "oblique"}))
    c.view = *v;
  c.distance_mm = o.number("distance_mm", 1e-3, 1e7);
  c.fovY_deg = o.number("fov_deg", 30.0, 0.1, 170.0);
  c.orthoHeight_mm = o.number("ortho_height_mm", 1e-3, 1e7);
  if (c.up && glm::length(*c.up) == 0) o.fail("up", "must not be the zero vector");
  if (c.eye && c.center && glm::length(*c.eye - *c.center) == 0) o.fail("eye", "must differ from center");
  o.finish();
  return c;
}

void parseRender(JsonObject o, Study& s) {
  if (auto m = o.choice("method", {"bf-sl1", "bf-sl2", "coh-sl1", "coh-sl2", "coh-sl3", "simul"}))
    parseMethod(*m, s.render.method);
  s.render.step_mm = o.number("step_mm", s.render.step_mm, 1e-3, 1e3);
  s.render.maxOpacity = float(o.number("max_opacity", s.render.maxOpacity, 1e-3, 1.0));
  if (auto i = o.choice("interpolation", {"trilinear", "nearest"}))
    s.render.interpolation = *i == "trilinear" ? Interpolation::Trilinear : Interpolation::Nearest;
  s.width = o.integer("width", s.width, 1, kMaxImageSide);
  s.height = o.integer("height", s.height, 1, kMaxImageSide);
  s.render.threads = o.integer("threads", s.render.threads, 0, 1024);
  o.finish();
}

void parseOutput(JsonObject o, Study& s) {
  if (auto d = o.string("dir")) s.output.dir = fs::path(*d);
  s.output.gif = o.boolean("gif").value_or(s.output.gif);
  s.output.gifFps = o.integer("gif_fps", s.output.gifFps, 1, 100);
  s.output.floatFrames = o.boolean("float").value_or(s.output.floatFrames);
  if (auto bg = o.vec3("background")) {
    for (int c = 0; c < 3; ++c)
      if ((*bg)[c] < 0 || (*bg)[c] > 1) o.fail("background", "components must be in [0, 1]");
    s.output.background = *bg;
  }
  o.finish();
}
}  // namespace

Study Study::parse(const json& j, const fs::path& file) {
  Study s;
  s.file = file;
  s.baseDir = file.has_parent_path() ? file.parent_path() : fs::path(".");
  JsonObject o(j, "", file.string());
  s.name = o.string("name").value_or(file.stem().string());
  const json* mods = o.raw("modalities");
  if (!mods) o.fail("modalities", "missing");
  if (!mods->is_array() || mods->empty()) o.fail("modalities", "expected a non-empty array");
  for (std::size_t i = 0; i < mods->size(); ++i)
    s.modalities.push_back(parseModality(JsonObject((*mods)[i], "/modalities/" + std::to_string(i), file.string()), i));
  for (std::size_t i = 0; i < s.modalities.size(); ++i)
    for (std::size_t k = 0; k < i; ++k)
      if (s.modalities[i].name == s.modalities[k].name)
        o.fail("modalities/" + std::to_string(i) + "/name", "duplicate modality name '" + s.modalities[i].name + "'");
  if (auto c = o.object("camera")) s.camera = parseCamera(*c);
  if (auto r = o.object("render")) parseRender(*r, s);
  if (auto out = o.object("output")) parseOutput(*out, s);
  o.finish();
  return s;
}

Study Study::load(const fs::path& file) {
  std::ifstream in(file);
  if (!in) throw InputError(file.string() + ": cannot open the study file");
  json j;
  try {
    j = json::parse(in);
  } catch (const json::parse_error& e) {
    throw InputError(file.string() + ": not valid JSON: " + e.what());
  }
  return parse(j, file);
}

fs::path Study::resolve(const fs::path& p) const { return p.is_absolute() ? p : baseDir / p; }

Camera fitCamera(const CameraSpec& spec, const glm::dvec3& lo, const glm::dvec3& hi, int width, int height) {
  Camera cam;
  cam.projection = spec.projection;
  cam.width = width;
  cam.height = height;
  cam.fovY_deg = spec.fovY_deg;
  const glm::dvec3 mid = 0.5 * (lo + hi);
  const double radius = std::max(0.5 * glm::length(hi - lo), 1e-3);
  cam.center = spec.center.value_or(mid);
  // LPS world: +x left, +y posterior, +z superior.
  glm::dvec3 dir(0, -1, 0), up(0, 0, 1);
  if (spec.view == "posterior") dir = {0, 1, 0};
  else if (spec.view == "left") dir = {1, 0, 0};
  else if (spec.view == "right") dir = {-1, 0, 0};
  else if (spec.view == "superior") dir = {0, 0, 1}, up = {0, -1, 0};
  else if (spec.view == "inferior") dir = {0, 0, -1}, up = {0, -1, 0};
  else if (spec.view == "oblique") dir = glm::normalize(glm::dvec3(0.55, -1.0, 0.45));
  const double fit = 1.08 * radius / std::sin(glm::radians(spec.fovY_deg) * 0.5);
  const double distance = spec.distance_mm.value_or(spec.projection == Projection::Perspective ? fit : 3.0 * radius);
  cam.eye = spec.eye.value_or(cam.center + dir * distance);
  cam.up = spec.up.value_or(up);
  if (glm::length(glm::cross(glm::normalize(cam.center - cam.eye), glm::normalize(cam.up))) < 1e-9)
    cam.up = std::abs(cam.up.z) > 0.5 ? glm::dvec3(0, -1, 0) : glm::dvec3(0, 0, 1);
  cam.orthoHeight_mm = spec.orthoHeight_mm.value_or(2.16 * radius);
  return cam;
}

}  // namespace tvcast
