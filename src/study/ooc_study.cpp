#include "study/ooc_study.h"

#include <algorithm>
#include <chrono>
#include <optional>
#include <nlohmann/json.hpp>
#include <ostream>

#include "core/folder_lock.h"
#include "core/json_object.h"
#include "trl/trl_codec.h"

namespace tvcast {

namespace fs = std::filesystem;

OutOfCorePlan planOutOfCore(const LoadedStudy& loaded, std::size_t budgetOverride) {
  const Study& study = loaded.study;
  const OutOfCoreSpec spec = study.outOfCore.value_or(OutOfCoreSpec{});
  if (study.camera.orbitDegPerFrame != 0.0)
    throw InputError(study.file.string() + ": /camera/orbit_deg_per_frame: an orbiting camera is not available out of core");
  for (std::size_t i = 0; i < loaded.tfChanges.size(); ++i)
    if (!loaded.tfChanges[i].empty())
      throw InputError(study.file.string() + ": /modalities/" + std::to_string(i) +
                       "/transfer_function_changes: not available out of core");
  OutOfCorePlan plan;
  plan.memoryBudget = budgetOverride ? budgetOverride : spec.memoryBudget;
  plan.storeDir = spec.store ? *spec.store
                 : (study.output.dir ? study.resolve(*study.output.dir) : fs::path("out") / study.name) / "store";
  plan.options.spanFrames = spec.spanFrames;
  const std::size_t budget = plan.memoryBudget;
  plan.options.blockBytes =
      spec.blockBytes.value_or(budget ? std::clamp<std::size_t>(budget / 16, 64u << 10, 256u << 20) : 64u << 20);
  plan.options.buildBytes = budget ? std::max<std::size_t>(budget / 2, 1u << 20) : std::size_t(1) << 30;
  return plan;
}

std::vector<StoreInput> storeInputs(const LoadedStudy& loaded) {
  std::vector<StoreInput> in;
  for (std::size_t i = 0; i < loaded.sequences.size(); ++i) {
    StoreInput s{loaded.sequences[i], loaded.codingTransferFunction(i), 0.0, nullptr};
    if (const auto region = loaded.sampleRegion(i))
      s.region = std::make_shared<const CellGrid>(region->cells(loaded.sequences[i].dims()));
    in.push_back(std::move(s));
  }
  return in;
}

namespace {

// Every string in a source that names an existing file: its size and modification time.
void fileStamps(const nlohmann::json& j, const Study& study, nlohmann::json& out) {
  if (j.is_string()) {
    std::error_code ec;
    const fs::path p = study.resolve(j.get<std::string>());
    if (fs::is_regular_file(p, ec)) {
      const auto t = fs::last_write_time(p, ec).time_since_epoch().count();
      out.push_back({p.string(), fs::file_size(p, ec), static_cast<long long>(t)});
    }
    return;
  }
  if (j.is_object() || j.is_array())
    for (const auto& v : j) fileStamps(v, study, out);
}

}  // namespace

std::string storeFingerprint(const LoadedStudy& loaded, const StoreOptions& options) {
  const Study& study = loaded.study;
  nlohmann::json j;
  j["span_frames"] = options.spanFrames;
  j["block_bytes"] = options.blockBytes;
  for (std::size_t i = 0; i < study.modalities.size(); ++i) {
    const ModalitySpec& m = study.modalities[i];
    nlohmann::json jm;
    jm["name"] = m.name;
    jm["source"] = m.source;
    nlohmann::json stamps = nlohmann::json::array();
    fileStamps(m.source, study, stamps);
    if (m.transform) {
      if (m.transform->file) fileStamps(m.transform->file->string(), study, stamps);
      jm["transform_invert"] = m.transform->invert;
    }
    jm["files"] = stamps;
    const TransferFunction coding = loaded.codingTransferFunction(i);
    jm["empty_threshold"] = coding.emptyThreshold;
    jm["gradients"] = coding.usesGradient();  // what the TRL codes and the blocks' halo
    nlohmann::json sel = nlohmann::json::array();
    for (const auto& r : coding.selection) sel.push_back({r.lo, r.hi});
    jm["selection"] = sel;
    // The world geometry (registration included) and the region as applied, cell by cell.
    const glm::dmat4& w = loaded.sequences[i].worldFromIndex();
    for (int c = 0; c < 4; ++c)
      for (int r = 0; r < 4; ++r) jm["world_from_index"].push_back(w[c][r]);
    const auto region = loaded.sampleRegion(i);
    jm["region"] = region ? std::to_string(fnv1a64(region->cells(loaded.sequences[i].dims()).flag)) : std::string("none");
    j["modalities"].push_back(jm);
  }
  const std::string text = j.dump();
  char hex[17];
  std::snprintf(hex, sizeof hex, "%016llx",
                static_cast<unsigned long long>(fnv1a64({reinterpret_cast<const std::uint8_t*>(text.data()), text.size()})));
  return hex;
}

fs::path storeLockFile(const fs::path& dir) {
  const fs::path parent = dir.parent_path().empty() ? fs::path(".") : dir.parent_path();
  std::string name(1, '.');  // appended, not "." + ...: g++ 12 warns falsely on that (-Wrestrict)
  name += dir.filename().string();
  name += ".tvcast-lock";
  return parent / name;
}

std::shared_ptr<const BlockStore> openOrBuildStore(const LoadedStudy& loaded, const OutOfCorePlan& plan,
                                                   std::ostream* log) {
  // The store stays locked while it is used: another process neither rebuilds it under this one
  // nor reads it while this one builds it; readers share their lock (the ranks of tvcast-mpi). The
  // lock file sits beside the store (which a rebuild replaces).
  const fs::path dir = plan.storeDir;
  const fs::path parent = dir.parent_path().empty() ? fs::path(".") : dir.parent_path();
  fs::create_directories(parent);
  struct Held {
    Held(const fs::path& lockFile, const std::string& what, bool shared) : lock(lockFile, what, shared) {}
    FolderLock lock;
    std::optional<BlockStore> store;
  };
  const std::string what = "the block store " + dir.string(), fingerprint = storeFingerprint(loaded, plan.options);
  auto held = std::make_shared<Held>(storeLockFile(dir), what, true);
  std::string why;
  held->store = BlockStore::open(dir, fingerprint, &why);
  if (!held->store) {  // to build it: alone
    held.reset();
    held = std::make_shared<Held>(storeLockFile(dir), what, false);
    held->store = BlockStore::open(dir, fingerprint, &why);
  }
  if (held->store) {
    if (log) *log << "block store " << dir.string() << ": " << held->store->blockCount() << " blocks, "
                  << (held->store->fileBytes() >> 10) << " KiB on disk\n";
  } else {
    if (log) *log << "building the block store " << dir.string() << " (" << why << ")\n";
    held->store = BlockStore::build(dir, storeInputs(loaded), plan.options, fingerprint);
    if (log) *log << "block store " << dir.string() << ": " << held->store->blockCount() << " blocks, "
                  << (held->store->fileBytes() >> 10) << " KiB on disk, built in " << held->store->buildSeconds() << " s\n";
  }
  return std::shared_ptr<const BlockStore>(held, &*held->store);
}

std::unique_ptr<OutOfCoreRenderer> makeOutOfCoreRenderer(const LoadedStudy& loaded,
                                                         std::shared_ptr<const BlockStore> store, const Camera& camera,
                                                         const RenderSettings& settings, std::size_t memoryBudget) {
  // A shaded static modality's normals, from its one frame (the in-core ones); a time-varying one
  // is lit from its blocks.
  std::vector<std::shared_ptr<const GradientVolume>> gradients(loaded.tfs.size());
  if (settings.compositing == Compositing::Emission)
    for (std::size_t m = 0; m < loaded.tfs.size(); ++m)
      if (loaded.tfs[m].usesGradient() && loaded.sequences[m].isStatic())
        gradients[m] = GradientVolume::of(loaded.sequences[m].frame(0), !loaded.tfs[m].gradientOpacity.empty(),
                                          settings.threads);
  std::vector<std::shared_ptr<const SampleRegion>> regions;
  for (std::size_t m = 0; m < loaded.tfs.size(); ++m) regions.push_back(loaded.sampleRegion(m));
  return std::make_unique<OutOfCoreRenderer>(std::move(store), loaded.tfs, loaded.study.fusion, camera, settings,
                                             memoryBudget, true, gradients, regions);
}

}  // namespace tvcast
