#include "output/study_export.h"

#include <cstdio>
#include <fstream>
#include <nlohmann/json.hpp>
#include <stdexcept>

#include "output/animation.h"
#include "output/output_stage.h"

namespace tvcast {

void exportStudy(const LoadedStudy& d, const std::filesystem::path& dir) {
  const Study& study = d.study;
  glm::dvec3 lo, hi;
  worldBounds(d.sequences, lo, hi);
  const Camera cam = fitCamera(study.camera, lo, hi, study.width, study.height);
  OutputStage stage(dir);
  nlohmann::json j;
  j["study"] = study.name;
  j["width"] = study.width;
  j["height"] = study.height;
  j["frames"] = d.frames();
  j["step_mm"] = study.render.step_mm;
  j["max_opacity"] = study.render.maxOpacity;
  j["compositing"] = study.render.compositing == Compositing::Mip ? "mip" : "emission";
  j["camera"] = {{"eye", {cam.eye.x, cam.eye.y, cam.eye.z}}, {"center", {cam.center.x, cam.center.y, cam.center.z}},
                 {"up", {cam.up.x, cam.up.y, cam.up.z}}, {"fov_deg", cam.fovY_deg},
                 {"projection", cam.projection == Projection::Perspective ? "perspective" : "orthographic"}};
  j["background"] = {study.output.background.x, study.output.background.y, study.output.background.z};
  j["modalities"] = nlohmann::json::array();
  for (std::size_t i = 0; i < d.sequences.size(); ++i) {
    const Sequence& s = d.sequences[i];
    const TransferFunction& tf = d.tfs[i];
    const std::string name = study.modalities[i].name;
    nlohmann::json m;
    m["name"] = name;
    m["dims"] = {s.dims().x, s.dims().y, s.dims().z};
    m["type"] = toString(s.type());
    nlohmann::json w = nlohmann::json::array();
    for (int r = 0; r < 4; ++r) w.push_back({s.worldFromIndex()[0][r], s.worldFromIndex()[1][r], s.worldFromIndex()[2][r], s.worldFromIndex()[3][r]});
    m["world_from_index"] = w;
    m["opacity_unit_mm"] = tf.opacityUnit_mm;
    if (tf.shading)  // Blinn-Phong lighting with the light at the eye unless "light" is given
      m["shading"] = {{"ambient", tf.shading->ambient}, {"diffuse", tf.shading->diffuse},
                      {"specular", tf.shading->specular}, {"shininess", tf.shading->shininess},
                      {"light", tf.shading->light ? nlohmann::json{tf.shading->light->x, tf.shading->light->y, tf.shading->light->z}
                                                  : nlohmann::json(nullptr)}};
    // The transfer function over 256 values of the range: what tvcast classifies (selection and
    // empty threshold applied) before the step correction.
    const ValueRange vr = s.valueRange();
    nlohmann::json table = nlohmann::json::array();
    for (int k = 0; k < 256; ++k) {
      const double v = vr.lo + (vr.hi - vr.lo) * k / 255.0;
      const bool zero = tf.empty(v) || !tf.selected(v);
      const glm::dvec3 c = tf.colorAt(v);
      table.push_back({v, zero ? 0.0 : tf.opacityAt(v), c.x, c.y, c.z});
    }
    m["table"] = table;  // [value, opacity, r, g, b]
    m["files"] = nlohmann::json::array();
    for (int f = 0; f < s.frameCount(); ++f) {
      char file[256];
      std::snprintf(file, sizeof file, "%s_frame_%04d.raw", name.c_str(), f);
      const Volume v = s.frame(f);
      std::ofstream out(stage.path(file), std::ios::binary);
      std::visit([&out](const auto& st) { out.write(reinterpret_cast<const char*>(st.data()), std::streamsize(st.size() * sizeof(st[0]))); },
                 v.storage());
      if (!out) throw std::runtime_error((dir / file).string() + ": cannot write");
      m["files"].push_back(file);
    }
    j["modalities"].push_back(m);
  }
  std::ofstream out(stage.path("export.json"));
  out << j.dump(1) << "\n";
  if (!out) throw std::runtime_error((dir / "export.json").string() + ": cannot write");
  out.close();
  stage.commit();
}

}  // namespace tvcast
