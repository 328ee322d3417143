#include "ooc_bench.h"


#include <chrono>
#include <cstdio>
#include <sstream>

#include "core/memory.h"
#include "core/parallel.h"
#include "core/seconds_since.h"
#include "output/animation.h"
#include "study/ooc_study.h"

namespace tvcast {

namespace {

using Clock = std::chrono::steady_clock;

// One out-of-core run of a method: its timing, its frames' hashes and its block accounting.
struct OutOfCoreRun {
  MethodTiming timing;
  std::vector<std::uint64_t> hashes;
  std::size_t peakResident = 0;
  std::int64_t reads = 0, rendered = 0, opaque = 0, unchanged = 0;
};

OutOfCoreRun runOutOfCoreMethod(const LoadedStudy& loaded, const std::shared_ptr<const BlockStore>& store,
                                const Camera& camera, const OutOfCorePlan& plan, Method m, int frames) {
  RenderSettings rs = loaded.study.render;
  rs.method = m;
  OutOfCoreRun run;
  run.timing.method = m;
  const auto t0 = Clock::now();
  auto renderer = makeOutOfCoreRenderer(loaded, store, camera, rs, plan.memoryBudget);
  renderer->preprocess();
  run.timing.preprocess_s = secondsSince(t0);
  renderer->render(0, frames - 1, wallClockFrames([&](int, const Image& image, const FrameStats& stats) {
    run.timing.frames.push_back(stats);
    run.hashes.push_back(imageHash(image));
    run.reads += stats.blocksRead, run.rendered += stats.blocksRendered;
    run.opaque += stats.blocksSkippedOpaque, run.unchanged += stats.blocksSkippedUnchanged;
  }, Clock::now()));
  summarizeTiming(run.timing);
  run.peakResident = renderer->peakResidentBytes();
  return run;
}

}  // namespace

OutOfCoreBenchResult runOutOfCoreBench(const LoadedStudy& loaded, const BenchOptions& opt, std::size_t budgetOverride) {
  const Study& study = loaded.study;
  const OutOfCorePlan plan = planOutOfCore(loaded, budgetOverride);
  OutOfCoreBenchResult out;
  static_cast<BenchHead&>(out) = BenchHead::of(loaded);
  out.memoryBudget = plan.memoryBudget;
  out.storeDir = plan.storeDir.string();
  auto t0 = Clock::now();
  std::ostringstream log;
  auto store = openOrBuildStore(loaded, plan, &log);
  out.store_s = secondsSince(t0);
  out.storeBuilt = log.str().find("building") != std::string::npos;
  std::fputs(log.str().c_str(), stderr);
  out.blocks = store->blockCount();
  out.storeBytes = store->fileBytes();
  for (const auto& m : store->modalities()) out.spans = std::max(out.spans, m.spans.size());

  glm::dvec3 lo, hi;
  worldBounds(loaded.sequences, lo, hi);
  const Camera camera = fitCamera(study.camera, lo, hi, study.width, study.height);
  std::vector<Method> methods{Method::BfSl1};
  for (Method m : opt.methods)
    if (m != Method::BfSl1 && OutOfCoreRenderer::supports(m)) methods.push_back(m);
  // Repeats run in rounds, every method once per round (BF-SL1 first), as in the in-core bench, so
  // that a slow or fast spell of the machine falls on all methods alike; each keeps its best round.
  std::vector<std::uint64_t> reference;
  std::vector<OutOfCoreRun> best(methods.size());
  std::vector<bool> identical(methods.size(), true);
  for (int rep = 0; rep < std::max(1, opt.repeat); ++rep)
    for (std::size_t mi = 0; mi < methods.size(); ++mi) {
      OutOfCoreRun run = runOutOfCoreMethod(loaded, store, camera, plan, methods[mi], out.frames);
      if (reference.empty()) reference = run.hashes;
      identical[mi] = identical[mi] && run.hashes == reference;
      if (rep == 0 || run.timing.total_s < best[mi].timing.total_s) best[mi] = std::move(run);
    }
  for (std::size_t mi = 0; mi < methods.size(); ++mi) {
    OutOfCoreRun& b = best[mi];
    b.timing.identical = identical[mi];
    out.methods.push_back(b.timing);
    out.peakResident.push_back(b.peakResident);
    out.blocksRead.push_back(b.reads);
    out.blocksRendered.push_back(b.rendered);
    out.blocksSkippedOpaque.push_back(b.opaque);
    out.blocksSkippedUnchanged.push_back(b.unchanged);
  }
  for (auto& m : out.methods) m.gain = m.total_s / out.methods.front().total_s;
  out.peakRssBytes = peakResidentSetBytes();
  return out;
}

nlohmann::json OutOfCoreBenchResult::toJson() const {
  nlohmann::json j = BenchHead::toJson();
  j["out_of_core"] = true;
  j["store"] = {{"dir", storeDir}, {"blocks", blocks}, {"spans", spans}, {"bytes", storeBytes},
                {"seconds", store_s}, {"built", storeBuilt}};
  j["memory_budget_bytes"] = memoryBudget;
  j["peak_rss_bytes"] = peakRssBytes;
  for (std::size_t i = 0; i < methods.size(); ++i) {
    const MethodTiming& m = methods[i];
    nlohmann::json r = timingJson(m);
    r["peak_resident_block_bytes"] = peakResident[i];
    r["blocks_read"] = blocksRead[i];
    r["blocks_rendered"] = blocksRendered[i];
    r["blocks_skipped_opaque"] = blocksSkippedOpaque[i];
    r["blocks_skipped_unchanged"] = blocksSkippedUnchanged[i];
    j["methods"].push_back(r);
  }
  return j;
}

std::string OutOfCoreBenchResult::table() const {
  std::ostringstream s;
  char line[320];
  std::snprintf(line, sizeof line,
                "%s out of core: %dx%d, %d frames, %d threads; store %s: %zu blocks in %zu span(s), %.1f MiB on disk, "
                "%s in %.2f s\nmemory budget %s, peak RSS %.1f MiB\n",
                study.c_str(), width, height, frames, threads, storeDir.c_str(), blocks, spans,
                double(storeBytes) / (1 << 20), storeBuilt ? "built" : "opened", store_s,
                memoryBudget ? (std::to_string(memoryBudget >> 20) + " MiB").c_str() : "none",
                double(peakRssBytes) / (1 << 20));
  s << line;
  s << "Method    PP (s)  First fr. (s)  next fr. (s)  gain   = BF-SL1  blocks read  rendered  skipped opaque/unchanged  peak blocks (MiB)\n";
  for (std::size_t i = 0; i < methods.size(); ++i) {
    const MethodTiming& m = methods[i];
    std::snprintf(line, sizeof line, "%-8s  %6.3f  %13.4f  %12.4f  %5.3f  %-6s  %11lld  %8lld  %9lld / %-9lld  %10.1f\n",
                  toString(m.method).c_str(), m.preprocess_s, m.firstFrame_s, m.nextFrames_s, m.gain,
                  m.identical ? "yes" : "NO", static_cast<long long>(blocksRead[i]),
                  static_cast<long long>(blocksRendered[i]), static_cast<long long>(blocksSkippedOpaque[i]),
                  static_cast<long long>(blocksSkippedUnchanged[i]), double(peakResident[i]) / (1 << 20));
    s << line;
  }
  s << "Table 3 row (total relative to BF-SL1):";
  for (const auto& m : methods)
    if (m.method != Method::BfSl1) {
      std::snprintf(line, sizeof line, " %s %.3f", toString(m.method).c_str(), m.gain);
      s << line;
    }
  s << "\n";
  return s.str();
}

}  // namespace tvcast
