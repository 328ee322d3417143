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

namespace {

// A file source's own frame times and unit ("frame_times_s", "frame_durations_s", "units"), over
// what the file and its sidecar say (tvcast study --bids writes them from inherited sidecars).
struct FileTiming {
  std::optional<std::vector<double>> starts, durations;
  std::optional<std::string> units;

  Sequence applyTo(Sequence s, const JsonObject& o) const {
    if (units) s.setUnits(*units);
    if (!starts && !durations) return s;
    const int frames = s.frameCount();
    for (const auto* v : {&starts, &durations})
      if (*v && int((*v)->size()) != frames)
        o.fail(v == &starts ? "frame_times_s" : "frame_durations_s",
               "expected " + std::to_string(frames) + " numbers, one per frame of the file");
    std::vector<FrameTiming> t = s.timing();
    for (int f = 0; f < frames; ++f) {
      if (starts) t[std::size_t(f)].start_s = (*starts)[std::size_t(f)];
      if (durations) t[std::size_t(f)].duration_s = (*durations)[std::size_t(f)];
      if (f > 0 && t[std::size_t(f)].start_s < t[std::size_t(f - 1)].start_s)
        o.fail("frame_times_s", "frame " + std::to_string(f) + " starts before the one before it");
    }
    return s.withTiming(std::move(t));
  }
};

FileTiming readFileTiming(JsonObject& o) {
  FileTiming t;
  // Seconds, each >= 0 (positive: > 0) and below 1e9.
  auto numbers = [&](const char* key, bool positive) -> std::optional<std::vector<double>> {
    const nlohmann::json* a = o.raw(key);
    if (!a) return std::nullopt;
    if (!a->is_array() || a->empty()) o.fail(key, "expected a list of seconds, one per frame");
    std::vector<double> v;
    for (const auto& x : *a) {
      const double s = x.is_number() ? x.get<double>() : -1.0;
      if (!(positive ? s > 0 : s >= 0) || !(s < 1e9)) o.fail(key, positive ? "expected seconds > 0" : "expected seconds >= 0");
      v.push_back(s);
    }
    return v;
  };
  t.starts = numbers("frame_times_s", false);
  t.durations = numbers("frame_durations_s", true);
  t.units = o.string("units");
  if (t.units && (t.units->empty() || t.units->size() > 32)) o.fail("units", "expected a short unit such as \"Bq/mL\"");
  return t;
}

}  // namespace

Sequence loadSource(const Study& study, const ModalitySpec& m, const SourceArrays* arrays, const FrameWindow* window) {
  JsonObject o(m.source, m.sourcePath, study.file.string());
  if (auto name = o.string("array")) {
    o.finish();
    const auto it = arrays ? arrays->find(*name) : SourceArrays::const_iterator{};
    if (!arrays || it == arrays->end())
      o.fail("array", "no array named '" + *name +
                          "' was given (array sources come from Python: tvcast.Study.from_dict(d, arrays={...}))");
    return it->second;
  }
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
    const FileTiming timing = readFileTiming(o);
    o.finish();
    return timing.applyTo(loadNifti(study.resolve(*file), memoryLimit, hold, window), o);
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
    const FileTiming timing = readFileTiming(o);
    o.finish();
    return timing.applyTo(loadNiftiFrames(files, memoryLimit, hold, window), o);
  }
  o.fail("phantom", "missing: a source needs \"phantom\", \"nifti\", \"frames\", \"dicom\" or \"array\"");
}

}  // namespace tvcast
