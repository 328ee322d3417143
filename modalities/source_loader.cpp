#include "source_loader.h"

#include "dicom_loader.h"
#include "json_object.h"
#include "nifti_loader.h"
#include "phantoms.h"

namespace tvcast {

Sequence loadSource(const Study& study, const ModalitySpec& m) {
  JsonObject o(m.source, m.sourcePath, study.file.string());
  if (auto name = o.choice("phantom", {"fireball", "movingball"})) {
    const bool fire = *name == "fireball";
    const int size = o.integer("size", fire ? 100 : 128, 2, kMaxPhantomSize);
    const int frames = o.integer("frames", fire ? 10 : 20, 1, kMaxPhantomFrames);
    o.finish();
    return fire ? makeFireball(size, frames) : makeMovingball(size, frames);
  }
  const std::size_t memoryLimit = physicalMemory() / 10 * 8;
  if (auto file = o.string("nifti")) {
    o.finish();
    return loadNifti(study.resolve(*file), memoryLimit);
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
    return loadNiftiFrames(files, memoryLimit);
  }
  o.fail("phantom", "missing: a source needs \"phantom\", \"nifti\", \"frames\" or \"dicom\"");
}

}  // namespace tvcast
