#pragma once
#include <filesystem>
#include <iosfwd>
#include <memory>
#include <string>
#include <vector>

#include "ooc/block_store.h"
#include "ooc/ooc_renderer.h"
#include "study/loaded_study.h"

namespace tvcast {

// How a study is rendered out of core: its store, the store's options and the memory budget.
struct OutOfCorePlan {
  std::filesystem::path storeDir;
  StoreOptions options;
  std::size_t memoryBudget = 0;  // 0: none
};

// The study's out_of_core settings, with `budgetOverride` (--memory-budget, 0: none) in place of
// its memory_budget. The default block size is a sixteenth of the budget (64 MiB without one), and
// the encoders of one pass over a span get half of it. Throws InputError naming the study file
// for what out-of-core rendering cannot do (an orbiting camera, changing transfer functions).
OutOfCorePlan planOutOfCore(const LoadedStudy& study, std::size_t budgetOverride);

// What the store encodes: per modality its raw frames, coding transfer function and region mask.
std::vector<StoreInput> storeInputs(const LoadedStudy& study);

// Names the inputs of a store: the modalities' sources (with the sizes and times of the files they
// name), transforms, empty thresholds, selections and regions, and the store's options.
std::string storeFingerprint(const LoadedStudy& study, const StoreOptions& options);

// The lock file beside a store (FolderLock): readers share it, a build holds it alone.
std::filesystem::path storeLockFile(const std::filesystem::path& storeDir);

// The study's store: opened when it is complete and was built from these inputs by this encoder,
// else (re)built by streaming the frames. Says which on `log`.
std::shared_ptr<const BlockStore> openOrBuildStore(const LoadedStudy& study, const OutOfCorePlan& plan,
                                                   std::ostream* log);

// A renderer of the study's store with the study's transfer functions and fusion.
std::unique_ptr<OutOfCoreRenderer> makeOutOfCoreRenderer(const LoadedStudy& study,
                                                         std::shared_ptr<const BlockStore> store,
                                                         const Camera& camera, const RenderSettings& settings,
                                                         std::size_t memoryBudget);

}  // namespace tvcast
