#include "study_loader.h"

#include <cmath>

#include "atlas_labels.h"
#include "core/json_object.h"
#include "core/memory.h"
#include "core/parallel.h"
#include "modality_presets.h"
#include "nifti_loader.h"
#include "source_loader.h"
#include "transform_io.h"

namespace tvcast {

namespace {

// worldFromIndex of a modality with its registration: the transform T maps world points to the
// modality's physical points (ITK's fixed-to-moving), so worldFromIndex = T^-1 * physicalFromIndex.
glm::dmat4 registered(const Study& study, const TransformSpec& t, const glm::dmat4& physicalFromIndex) {
  glm::dmat4 m(1.0);
  if (t.file) {
    try {
      m = readTransformFile(*t.file);
    } catch (const std::exception& e) {
      throw InputError(study.file.string() + ": " + t.path + "/file: " + e.what());
    }
  } else {
    m = *t.matrix;
  }
  if (!(std::abs(glm::determinant(glm::dmat3(m))) > 1e-12))
    throw InputError(study.file.string() + ": " + t.path + ": the transform is singular");
  const glm::dmat4 worldToPhysical = t.invert ? glm::inverse(m) : m;
  const glm::dmat4 worldFromIndex = glm::inverse(worldToPhysical) * physicalFromIndex;
  if (const std::string why = geometryProblem(worldFromIndex); !why.empty())
    throw InputError(study.file.string() + ": " + t.path + ": the transform cannot place the modality: " + why);
  return worldFromIndex;
}

}  // namespace

Region loadRegion(const RegionSpec& spec, const std::string& studyFile) {
  auto fail = [&](const std::string& what) -> InputError { return InputError(studyFile + ": " + spec.path + ": " + what); };
  try {
    switch (spec.kind) {
      case Region::Kind::Plane: return Region::plane(spec.point, spec.normal);
      case Region::Kind::Box: return Region::box(spec.center, spec.size, spec.axes);
      case Region::Kind::Labels: {
        const Sequence atlas = loadNifti(spec.atlas, inputMemoryLimit());
        if (atlas.frameCount() != 1) throw fail(spec.atlas.string() + ": a label atlas must be one 3D volume");
        std::vector<int> inside = spec.values;
        if (!spec.match.empty()) {
          const AtlasLabels labels = AtlasLabels::read(spec.labelNames);
          for (const auto& pattern : spec.match) {
            const std::vector<int> m = labels.matching(pattern);
            if (m.empty()) throw fail("no label of " + spec.labelNames.string() + " matches '" + pattern + "'");
            inside.insert(inside.end(), m.begin(), m.end());
          }
        }
        return Region::labels(atlas.frame(0), inside, spec.smooth);
      }
      case Region::Kind::Intersection:
      case Region::Kind::Union:
      case Region::Kind::Complement: {
        std::vector<Region> children;
        for (const auto& c : spec.children) children.push_back(loadRegion(c, studyFile));
        return Region::combine(spec.kind, std::move(children));
      }
    }
  } catch (const InputError&) {
    throw;
  } catch (const std::exception& e) {
    throw fail(e.what());
  }
  throw fail("unknown region");
}

LoadedStudy loadStudy(const Study& study, const SourceArrays* arrays, const FrameWindow* window) {
  startThreads(study.render.threads);  // while the sources are read (once per process)
  LoadedStudy d{study, {}, {}, {}, {}};
  for (std::size_t i = 0; i < study.modalities.size(); ++i) {
    const ModalitySpec& m = study.modalities[i];
    Sequence s = loadSource(study, m, arrays, window);
    if (m.transform) s = s.withWorldFromIndex(registered(study, *m.transform, s.worldFromIndex()));
    d.tfs.push_back(m.transferFunction.over(presetTransferFunction(m.kind, s.valueRange())));
    std::vector<LoadedStudy::TransferFunctionChange> changes;
    TransferFunction current = d.tfs.back();
    for (const auto& c : m.transferFunctionChanges) {
      current = c.spec.over(current);
      changes.push_back({c.frame, current});
    }
    d.tfChanges.push_back(std::move(changes));
    d.sequences.push_back(std::move(s));
  }
  // A transfer function change at a frame the study does not have cannot mean anything.
  const int frames = d.frames();
  for (std::size_t i = 0; i < study.modalities.size(); ++i)
    for (std::size_t c = 0; c < study.modalities[i].transferFunctionChanges.size(); ++c)
      if (const int f = study.modalities[i].transferFunctionChanges[c].frame; f >= frames)
        throw InputError(study.file.string() + ": /modalities/" + std::to_string(i) + "/transfer_function_changes/" +
                         std::to_string(c) + "/frame: frame " + std::to_string(f) + " is past the study's last (" +
                         std::to_string(frames - 1) + ")");
  // Each modality's regions, intersected.
  std::vector<std::vector<Region>> per(study.modalities.size());
  for (const auto& use : study.regions) {
    const Region r = loadRegion(use.region, study.file.string());
    for (const auto& name : use.applyTo)
      for (std::size_t i = 0; i < study.modalities.size(); ++i)
        if (study.modalities[i].name == name) per[i].push_back(r);
  }
  for (auto& list : per) {
    if (list.empty()) d.regions.push_back(nullptr);
    else if (list.size() == 1) d.regions.push_back(std::make_shared<const Region>(std::move(list[0])));
    else d.regions.push_back(std::make_shared<const Region>(Region::combine(Region::Kind::Intersection, std::move(list))));
  }
  return d;
}

}  // namespace tvcast
