#include "study/study.h"

#include <cmath>
#include <fstream>

#include "classify/colormap.h"
#include "core/json_object.h"
#include "core/memory.h"
#include "trl/trl.h"

namespace tvcast {

namespace fs = std::filesystem;
using nlohmann::json;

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
  if (shading) tf.shading = *shading;
  if (gradientOpacity) tf.gradientOpacity = *gradientOpacity;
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

// "shading": true (the default lighting), false (off) or {"ambient": a, "diffuse": d, "specular":
// s, "shininess": n, "light": [x, y, z]}.
std::optional<TransferFunction::Shading> parseShading(JsonObject& o) {
  const json* j = o.raw("shading");
  if (j->is_boolean()) {
    if (!j->get<bool>()) return std::nullopt;
    return TransferFunction::Shading{};
  }
  auto so = o.object("shading");
  TransferFunction::Shading sh;
  sh.ambient = so->number("ambient", sh.ambient, 0.0, 10.0);
  sh.diffuse = so->number("diffuse", sh.diffuse, 0.0, 10.0);
  sh.specular = so->number("specular", sh.specular, 0.0, 10.0);
  sh.shininess = so->number("shininess", sh.shininess, 1.0, 1024.0);
  if (auto l = so->vec3("light")) {
    if (!(glm::length(*l) > 0) || !std::isfinite(glm::length(*l))) so->fail("light", "must be a finite non-zero direction");
    sh.light = glm::normalize(*l);
  }
  so->finish();
  return sh;
}

std::vector<TransferFunction::OpacityPoint> parseOpacityPoints(JsonObject& o, const std::string& key) {
  auto rows = o.rows(key, 2);
  if (rows->empty()) o.fail(key, "needs at least one [value, opacity] point");
  std::vector<TransferFunction::OpacityPoint> pts;
  for (std::size_t r = 0; r < rows->size(); ++r) {
    const auto& row = (*rows)[r];
    if (row[1] < 0 || row[1] > 1) o.fail(key + "/" + std::to_string(r), "opacity must be in [0, 1]");
    if (r > 0 && row[0] < pts.back().value) o.fail(key + "/" + std::to_string(r), "values must be ascending");
    pts.push_back({row[0], row[1]});
  }
  return pts;
}

TransferFunctionSpec parseTransferFunction(JsonObject o) {
  TransferFunctionSpec tf;
  if (o.has("opacity")) tf.opacity = parseOpacityPoints(o, "opacity");
  if (o.has("gradient_opacity")) {
    tf.gradientOpacity = parseOpacityPoints(o, "gradient_opacity");
    if (tf.gradientOpacity->front().value < 0) o.fail("gradient_opacity/0", "gradient magnitudes are >= 0");
  }
  if (o.has("shading")) tf.shading = parseShading(o);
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

glm::dmat3 parseAxes(JsonObject& o, const std::string& key) {
  auto rows = o.rows(key, 3);
  if (!rows) return glm::dmat3(1.0);
  if (rows->size() != 3) o.fail(key, "expected three axes [[x, y, z], [x, y, z], [x, y, z]]");
  glm::dmat3 a;
  for (int c = 0; c < 3; ++c) {
    a[c] = glm::dvec3((*rows)[std::size_t(c)][0], (*rows)[std::size_t(c)][1], (*rows)[std::size_t(c)][2]);
    if (!(glm::length(a[c]) > 0)) o.fail(key + "/" + std::to_string(c), "an axis must not be the zero vector");
  }
  return a;
}

// {"hemisphere": "left" | "right"[, "plane": {"point": [...], "normal": [...]}]}: the half of the
// world on that side of the mid-sagittal plane, by default x = 0 (the MNI / atlas midline; LPS +x is
// the subject's left).
RegionSpec parseHemisphere(JsonObject& o) {
  const auto side = o.choice("hemisphere", {"left", "right"});
  RegionSpec r;
  r.kind = Region::Kind::Plane;
  r.point = glm::dvec3(0.0);
  glm::dvec3 normal(1.0, 0.0, 0.0);
  if (auto p = o.object("plane")) {
    auto point = p->vec3("point"), n = p->vec3("normal");
    if (!point) p->fail("point", "missing");
    if (!n) p->fail("normal", "missing");
    if (!(std::abs(n->x) > 1e-6 * glm::length(*n))) p->fail("normal", "a midline's normal must point left or right (x)");
    r.point = *point;
    normal = n->x > 0 ? *n : -*n;  // towards the left
    p->finish();
  }
  r.normal = *side == "left" ? normal : -normal;
  return r;
}

RegionSpec parseRegion(JsonObject o, const Study& study, int depth = 0) {
  RegionSpec r;
  r.path = o.path();
  if (depth >= kMaxRegionDepth)
    throw InputError(o.file() + ": " + o.path() + ": regions nest at most " + std::to_string(kMaxRegionDepth) +
                     " deep (intersection, union, complement)");
  auto children = [&](const std::string& key) {
    const json* list = o.raw(key);
    if (!list->is_array() || list->empty()) o.fail(key, "expected a non-empty array of regions");
    for (std::size_t i = 0; i < list->size(); ++i)
      r.children.push_back(
          parseRegion(JsonObject((*list)[i], o.pathOf(key) + "/" + std::to_string(i), o.file()), study, depth + 1));
  };
  int forms = 0;
  for (const char* k : {"plane", "box", "labels", "intersection", "union", "complement", "hemisphere"}) forms += o.has(k) ? 1 : 0;
  if (o.has("hemisphere") && o.has("plane")) --forms;  // "plane" is then the hemisphere's midline
  if (forms != 1)
    o.fail("plane", "a region is exactly one of \"plane\", \"box\", \"labels\", \"intersection\", \"union\", "
                    "\"complement\", \"hemisphere\"");
  if (o.has("hemisphere")) {
    const std::string path = r.path;
    r = parseHemisphere(o);
    r.path = path;
  } else if (auto p = o.object("plane")) {
    r.kind = Region::Kind::Plane;
    auto point = p->vec3("point"), normal = p->vec3("normal");
    if (!point) p->fail("point", "missing");
    if (!normal) p->fail("normal", "missing");
    if (!(glm::length(*normal) > 0)) p->fail("normal", "must not be the zero vector");
    r.point = *point;
    r.normal = *normal;
    p->finish();
  } else if (auto b = o.object("box")) {
    r.kind = Region::Kind::Box;
    auto center = b->vec3("center"), size = b->vec3("size");
    if (!center) b->fail("center", "missing");
    if (!size) b->fail("size", "missing");
    if (!(size->x > 0 && size->y > 0 && size->z > 0)) b->fail("size", "every size must be > 0 mm");
    r.center = *center;
    r.size = *size;
    r.axes = parseAxes(*b, "axes");
    b->finish();
  } else if (auto l = o.object("labels")) {
    r.kind = Region::Kind::Labels;
    auto atlas = l->string("atlas");
    if (!atlas) l->fail("atlas", "missing: a label atlas volume (NIfTI)");
    r.atlas = study.resolve(*atlas);
    if (auto names = l->string("names")) r.labelNames = study.resolve(*names);
    if (const json* m = l->raw("match")) {
      if (r.labelNames.empty()) l->fail("match", "needs \"names\", the atlas's label list");
      if (!m->is_array() || m->empty()) l->fail("match", "expected a non-empty array of name patterns");
      for (std::size_t i = 0; i < m->size(); ++i) {
        if (!(*m)[i].is_string()) l->fail("match/" + std::to_string(i), "expected a name pattern");
        r.match.push_back((*m)[i].get<std::string>());
      }
    }
    if (const json* v = l->raw("values")) {
      if (!v->is_array() || v->empty()) l->fail("values", "expected a non-empty array of label values");
      for (std::size_t i = 0; i < v->size(); ++i) {
        if (!(*v)[i].is_number_integer() || (*v)[i].get<long>() < 0 || (*v)[i].get<long>() > 65535)
          l->fail("values/" + std::to_string(i), "expected a label value in [0, 65535]");
        r.values.push_back((*v)[i].get<int>());
      }
    }
    if (r.match.empty() && r.values.empty()) l->fail("match", "missing: give \"match\" (name patterns) or \"values\"");
    r.smooth = l->boolean("smooth").value_or(false);
    l->finish();
  } else if (o.has("intersection")) {
    r.kind = Region::Kind::Intersection;
    children("intersection");
  } else if (o.has("union")) {
    r.kind = Region::Kind::Union;
    children("union");
  } else {
    r.kind = Region::Kind::Complement;
    const json* c = o.raw("complement");
    if (!c->is_object()) o.fail("complement", "expected one region");
    r.children.push_back(parseRegion(JsonObject(*c, o.pathOf("complement"), o.file()), study, depth + 1));
  }
  o.finish();
  return r;
}

TransformSpec parseTransform(JsonObject o, const Study& study) {
  TransformSpec t;
  t.path = o.path();
  if (auto f = o.string("file")) t.file = study.resolve(*f);
  if (auto rows = o.rows("matrix", 4)) {
    if (rows->size() != 4) o.fail("matrix", "expected 4 rows of 4 numbers");
    glm::dmat4 m(1.0);
    for (int r = 0; r < 4; ++r)
      for (int c = 0; c < 4; ++c) m[c][r] = (*rows)[std::size_t(r)][std::size_t(c)];
    if (m[0][3] != 0 || m[1][3] != 0 || m[2][3] != 0 || m[3][3] != 1) o.fail("matrix", "the last row must be [0, 0, 0, 1]");
    if (!(std::abs(glm::determinant(glm::dmat3(m))) > 1e-12)) o.fail("matrix", "the matrix is singular");
    t.matrix = m;
  }
  if (t.file.has_value() == t.matrix.has_value()) o.fail("file", "give exactly one of \"file\" and \"matrix\"");
  t.invert = o.boolean("invert").value_or(false);
  o.finish();
  return t;
}

ModalitySpec parseModality(JsonObject o, std::size_t index, const Study& study) {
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
  if (auto t = o.object("transform")) m.transform = parseTransform(*t, study);
  if (const json* changes = o.raw("transfer_function_changes")) {
    if (!changes->is_array()) o.fail("transfer_function_changes", "expected an array of {\"frame\": F, \"transfer_function\": {...}}");
    for (std::size_t i = 0; i < changes->size(); ++i) {
      JsonObject c((*changes)[i], o.pathOf("transfer_function_changes") + "/" + std::to_string(i), o.file());
      ModalitySpec::TransferFunctionChange ch;
      auto frame = c.integer("frame", 1, 1 << 20);
      if (!frame) c.fail("frame", "missing: the first frame (>= 1) the change applies to");
      if (!m.transferFunctionChanges.empty() && *frame <= m.transferFunctionChanges.back().frame)
        c.fail("frame", "changes must come in ascending frames");
      ch.frame = *frame;
      auto tf = c.object("transfer_function");
      if (!tf) c.fail("transfer_function", "missing");
      ch.spec = parseTransferFunction(*tf);
      c.finish();
      m.transferFunctionChanges.push_back(std::move(ch));
    }
  }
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
  c.orbitDegPerFrame = o.number("orbit_deg_per_frame", 0.0, -360.0, 360.0);
  c.orthoHeight_mm = o.number("ortho_height_mm", 1e-3, 1e7);
  if (c.up && glm::length(*c.up) == 0) o.fail("up", "must not be the zero vector");
  c.where = o.file() + ": " + o.path();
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
  s.render.jitter = o.boolean("jitter").value_or(s.render.jitter);
  if (auto c = o.choice("compositing", {"emission", "mip"}))
    s.render.compositing = *c == "mip" ? Compositing::Mip : Compositing::Emission;
  o.finish();
}

void parseOutput(JsonObject o, Study& s) {
  if (auto d = o.string("dir")) s.output.dir = fs::path(*d);
  s.output.gif = o.boolean("gif").value_or(s.output.gif);
  s.output.gifFps = o.integer("gif_fps", s.output.gifFps, 1, 100);
  s.output.floatFrames = o.boolean("float").value_or(s.output.floatFrames);
  s.output.annotations = o.boolean("annotations").value_or(s.output.annotations);
  s.output.viewer = o.boolean("viewer").value_or(s.output.viewer);
  if (auto container = o.choice("video", {"mp4", "webm"})) {
    VideoSpec v;
    v.container = *container;
    v.fps = o.integer("fps", v.fps, 1, 120);
    v.timeTrue = o.boolean("time_true").value_or(false);
    v.length_s = o.number("length_s", 0.0, 0.0, 3600.0);
    if (v.length_s > 0 && !v.timeTrue) o.fail("length_s", "only with \"time_true\": true (else the length is frames / fps)");
    if (auto chroma = o.choice("chroma", {"420", "444"})) v.chroma444 = *chroma == "444";
    v.crf = o.integer("crf", 0, v.container == "mp4" ? 51 : 63);
    s.output.video = v;
  } else {
    for (const char* key : {"fps", "time_true", "length_s", "chroma", "crf"})
      if (o.has(key)) o.fail(key, "a video setting without \"video\": \"mp4\" or \"webm\"");
  }
  if (auto bg = o.vec3("background")) {
    for (int c = 0; c < 3; ++c)
      if ((*bg)[c] < 0 || (*bg)[c] > 1) o.fail("background", "components must be in [0, 1]");
    s.output.background = *bg;
  }
  o.finish();
}
// A byte size given as a number of bytes or a string such as "512M", "2G".
std::size_t byteSize(JsonObject& o, const std::string& key) {
  const json* v = o.raw(key);
  if (v->is_number_unsigned() || (v->is_number_integer() && v->get<long long>() > 0)) return v->get<std::size_t>();
  if (!v->is_string()) o.fail(key, "expected a size such as \"512M\" or \"2G\"");
  try {
    return parseByteSize(v->get<std::string>(), key);
  } catch (const std::invalid_argument& e) {
    o.fail(key, e.what());
  }
}

OutOfCoreSpec parseOutOfCore(JsonObject o, const Study& s) {
  OutOfCoreSpec spec;
  if (auto d = o.string("store")) spec.store = s.resolve(*d);
  spec.spanFrames = o.integer("span_frames", 0, 0, Trl::kMaxFrames);
  if (o.has("memory_budget")) spec.memoryBudget = byteSize(o, "memory_budget");
  if (o.has("block_bytes")) spec.blockBytes = byteSize(o, "block_bytes");
  o.finish();
  return spec;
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
    s.modalities.push_back(parseModality(JsonObject((*mods)[i], "/modalities/" + std::to_string(i), file.string()), i, s));
  if (s.modalities.size() > std::size_t(kMaxModalities))
    o.fail("modalities", "at most " + std::to_string(kMaxModalities) + " modalities in one study");
  for (std::size_t i = 0; i < s.modalities.size(); ++i)
    for (std::size_t k = 0; k < i; ++k)
      if (s.modalities[i].name == s.modalities[k].name)
        o.fail("modalities/" + std::to_string(i) + "/name", "duplicate modality name '" + s.modalities[i].name + "'");
  if (auto f = o.choice("fusion", {"overlay", "mix"})) parseFusionMode(*f, s.fusion);
  if (const json* regions = o.raw("regions")) {
    if (!regions->is_array()) o.fail("regions", "expected an array of {\"apply_to\": [...], \"region\": {...}}");
    for (std::size_t i = 0; i < regions->size(); ++i) {
      JsonObject u((*regions)[i], "/regions/" + std::to_string(i), file.string());
      RegionUse use;
      use.path = u.path();
      const json* names = u.raw("apply_to");
      if (names) {
        if (!names->is_array() || names->empty()) u.fail("apply_to", "expected a non-empty array of modality names");
        for (std::size_t k = 0; k < names->size(); ++k) {
          const std::string where = "apply_to/" + std::to_string(k);
          if (!(*names)[k].is_string()) u.fail(where, "expected a modality name");
          const std::string n = (*names)[k].get<std::string>();
          bool known = false;
          for (const auto& m : s.modalities) known = known || m.name == n;
          if (!known) u.fail(where, "no modality is named '" + n + "'");
          use.applyTo.push_back(n);
        }
      } else {
        for (const auto& m : s.modalities) use.applyTo.push_back(m.name);
      }
      auto region = u.object("region");
      if (!region) u.fail("region", "missing");
      use.region = parseRegion(*region, s);
      u.finish();
      s.regions.push_back(std::move(use));
    }
  }
  s.camera.where = file.string() + ": /camera";
  if (auto c = o.object("camera")) s.camera = parseCamera(*c);
  if (auto r = o.object("render")) parseRender(*r, s);
  if (auto out = o.object("output")) parseOutput(*out, s);
  if (auto ooc = o.object("out_of_core")) s.outOfCore = parseOutOfCore(*ooc, s);
  o.finish();
  return s;
}

Study Study::load(const fs::path& file) {
  return parse(readJsonFile(file, "the study file"), file);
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
  if (glm::length(glm::cross(glm::normalize(cam.center - cam.eye), glm::normalize(cam.up))) < 1e-6) {
    // An up the study gives cannot be along the view; a preset's is turned aside.
    if (spec.up) throw InputError(spec.where + "/up: is parallel to the view direction (from the eye to the centre)");
    cam.up = std::abs(cam.up.z) > 0.5 ? glm::dvec3(0, -1, 0) : glm::dvec3(0, 0, 1);
  }
  cam.orthoHeight_mm = spec.orthoHeight_mm.value_or(2.16 * radius);
  return cam;
}

}  // namespace tvcast
