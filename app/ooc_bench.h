#pragma once
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "bench.h"
#include "study/loaded_study.h"

namespace tvcast {

struct OutOfCoreBenchResult : BenchHead {
  std::string storeDir;
  std::size_t memoryBudget = 0, blocks = 0, spans = 0;
  std::uint64_t storeBytes = 0;
  double store_s = 0;           // opening, or building, the store
  bool storeBuilt = false;
  std::size_t peakRssBytes = 0;  // the process's peak resident set, store build included
  std::vector<MethodTiming> methods;  // BF-SL1 first; gains relative to it
  std::vector<std::size_t> peakResident;  // per method: resident blocks at most
  std::vector<std::int64_t> blocksRead, blocksRendered, blocksSkippedOpaque, blocksSkippedUnchanged;
  nlohmann::json toJson() const;
  // The paper's Table 2 for the out-of-core methods and its Table 3 row.
  std::string table() const;
};

// Renders the study out of core with every method that supports it (bf-sl1, coh-sl1, coh-sl3,
// simul), each from the same store under the same budget; every frame is checked against
// BF-SL1's. budgetOverride: --memory-budget (0: the study's).
OutOfCoreBenchResult runOutOfCoreBench(const LoadedStudy& study, const BenchOptions& options,
                                       std::size_t budgetOverride);

}  // namespace tvcast
