#include "source_loader.h"

#include <algorithm>
#include <cmath>

#include "core/json_object.h"
#include "core/memory.h"
#include "dicom_loader.h"
#include "nifti_loader.h"
#include "phantoms.h"

namespace tvcast {

std::size_t sourceHoldBytes(const Study& study) {
  std::size_t hold = physicalMemory() / 4;
  if (study.outOfCore && study.outOfCore->memoryBudget > 0) hold = std::min(hold, study.outOfCore->memoryBudget / 4);
  return hold;
}

Sequence loadSource(const Study& study, const ModalitySpec& m) {
  JsonObject o(m.source, m.sourcePath, study.file.string());
  if (auto name = o.choice("phantom", {"fireball", "movingball", "noise"})) {
    if (*name == "noise") {
      const int size = o.integer("size", 32, 1, kMaxPhantomSize);
      Dims d{size, size, size};
      if (auto dims = o.vec3("dims")) {
        for (int a = 0; a < 3; ++a) {
          const double v = (*dims)[a];
          if (v < 1 || v > kMaxPhantomSize || v != std::floor(v))
            o.fail("dims", "expected integers in [1, " + std::to_string(kMaxPhantomSize) + "]");
        }
        d = Dims{int((*dims)[0]), int((*dims)[1]), int((*dims)[2])};
      }
      const int frames = o.integer("frames", 10, 1, kMaxPhantomFrames);
      const double change = o.number("change", 1.0, 0.0, 1.0), empty = o.number("empty", 0.5, 0.0, 1.0);
      const int seed = o.integer("seed", 1, 0, 1 << 30);
      glm::dvec3 spacing(1.0);
      if (auto s = o.vec3("spacing")) {
        if (!(s->x > 0 && s->y > 0 && s->z > 0)) o.fail("spacing", "every spacing must be > 0 mm");
        spacing = *s;
      }
      o.finish();
      return makeNoise(d, frames, change, empty, std::uint32_t(seed), spacing);
    }
    const bool fire = *name == "fireball";
    const int size = o.integer("size", fire ? 100 : 128, 2, kMaxPhantomSize);
    const int frames = o.integer("frames", fire ? 10 : 20, 1, kMaxPhantomFrames);
    o.finish();
    return fire ? makeFireball(size, frames) : makeMovingball(size, frames);
  }
  const std::size_t memoryLimit = inputMemoryLimit(), hold = sourceHoldBytes(study);
  if (auto file = o.string("nifti")) {
    o.finish();
    return loadNifti(study.resolve(*file), memoryLimit, hold);
  }
  if (auto dir = o.string("dicom")) {
    const std::string series = o.string("series").value_or("");
    o.finish();
    return loadDicom(study.resolve(*dir), series, memoryLimit);
  }
  if (const auto* list = o.raw("frames")) {
    if (!list->is_array() || list->empty()) o.fail("frames", "expected a non-empty array of file names");
    std::vector<std::filesystem::path> files;
    for (std::size_t i = 0; i < list->size(); ++i) {
      if (!(*list)[i].is_string()) o.fail("frames/" + std::to_string(i), "expected a file name");
      files.push_back(study.resolve((*list)[i].get<std::string>()));
    }
    o.finish();
    return loadNiftiFrames(files, memoryLimit, hold);
  }
  o.fail("phantom", "missing: a source needs \"phantom\", \"nifti\", \"frames\" or \"dicom\"");
}

}  // namespace tvcast
