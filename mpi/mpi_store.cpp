#include "mpi_store.h"

#include <chrono>
#include <filesystem>
#include <memory>
#include <nlohmann/json.hpp>

#include "core/folder_lock.h"
#include "core/seconds_since.h"
#include "mpi_context.h"
#include "mpi_render.h"
#include "ooc/store_manifest.h"

namespace tvcast::mpi {

namespace fs = std::filesystem;

namespace {

template <class Work>
void attemptStore(StoreShare& s, const Work& work) {
  try {
    work();
  } catch (const std::exception& e) {
    s.failed = true;
    s.error = e.what();
  }
}

// 1. Rank 0: the store is current (empty), or the build folder it prepared under its lock.
std::string beginOnRankZero(const LoadedStudy& d, const OutOfCorePlan& plan, std::unique_ptr<FolderLock>& lock,
                            StoreShare& out) {
  std::string tmp;
  attemptStore(out, [&] {
    const fs::path dir = plan.storeDir;
    fs::create_directories(dir.parent_path().empty() ? fs::path(".") : dir.parent_path());
    lock = std::make_unique<FolderLock>(storeLockFile(dir), "the block store " + dir.string());
    std::string why;
    if (BlockStore::open(dir, storeFingerprint(d, plan.options), &why)) {
      std::fprintf(stderr, "block store %s: current\n", dir.string().c_str());
      return;
    }
    std::fprintf(stderr, "building the block store %s on every rank (%s)\n", dir.string().c_str(), why.c_str());
    tmp = BlockStore::beginBuild(dir).string();
  });
  return tmp;
}

// 2. Every rank: its spans into the build folder, as a part of the manifest (JSON text).
std::string encodeMine(const LoadedStudy& d, const OutOfCorePlan& plan, const fs::path& tmp, int rank, int ranks,
                       StoreShare& out) {
  std::string part;
  attemptStore(out, [&] {
    const int frames = d.frames();
    const int span = plan.options.spanFrames > 0 ? plan.options.spanFrames : frames;
    const auto [lo, hi] = runOf(rank, ranks, 0, frames - 1, span);
    const std::vector<StoredModality> mods = BlockStore::encodeSpans(tmp, storeInputs(d), plan.options, [&](int first) {
      return first >= lo && first <= hi;
    });
    for (const auto& m : mods) out.spansEncoded += int(m.spans.size());
    part = partJson(mods).dump();
  });
  return part;
}

}  // namespace

bool buildStoreOnRanks(const LoadedStudy& d, const OutOfCorePlan& plan, int rank, int ranks, StoreShare& out) {
  const auto start = std::chrono::steady_clock::now();
  std::unique_ptr<FolderLock> lock;  // rank 0, while it decides and builds
  const std::string tmp = broadcast(rank == 0 ? beginOnRankZero(d, plan, lock, out) : std::string());
  if (anyFailed(out.failed)) return false;
  bool ok = true;
  if (!tmp.empty()) {
    const std::string part = encodeMine(d, plan, tmp, rank, ranks, out);
    const std::vector<std::string> parts = gather(out.failed ? std::string() : part);
    ok = !anyFailed(out.failed);
    if (rank == 0) {
      if (ok)
        attemptStore(out, [&] {
          std::vector<std::vector<StoredModality>> all;
          for (std::size_t r = 0; r < parts.size(); ++r)
            all.push_back(parsePart(nlohmann::json::parse(parts[r]), "rank " + std::to_string(r) + "'s part of the store",
                                    plan.options.spanFrames));
          const double seconds = secondsSince(start);
          const BlockStore store = BlockStore::commitBuild(plan.storeDir, tmp, all, plan.options,
                                                           storeFingerprint(d, plan.options), seconds);
          std::fprintf(stderr, "block store %s: %zu blocks, %llu KiB on disk, built in %.3f s\n", plan.storeDir.string().c_str(),
                       store.blockCount(), static_cast<unsigned long long>(store.fileBytes() >> 10), seconds);
        });
      if (!ok || out.failed) BlockStore::abandonBuild(tmp);
    }
    ok = !anyFailed(out.failed) && ok;
  }
  out.seconds = secondsSince(start);
  return ok;
}

}  // namespace tvcast::mpi
