// tvcast store STUDY.json: opens the study's out-of-core block store, or builds it by streaming
// the frames, and lists its blocks.
#include <algorithm>
#include <climits>
#include <cstdio>
#include <iostream>
#include <memory>

#include "command_line.h"
#include "core/memory.h"
#include "study/ooc_study.h"
#include "study_loader.h"

namespace tvcast {

namespace {

int runStore(const std::string& file, const StudyOverrides& overrides) {
  Study study = Study::load(file);
  const std::size_t memoryBudget = overrides.applyTo(study);
  const LoadedStudy d = loadStudy(study);
  const OutOfCorePlan plan = planOutOfCore(d, memoryBudget);
  const auto store = openOrBuildStore(d, plan, &std::cout);
  for (const auto& m : store->modalities()) {
    std::size_t blocks = 0, smallest = SIZE_MAX, largest = 0;
    std::uint64_t bytes = 0;
    for (const auto& s : m.spans)
      for (const auto& b : s.blocks) {
        ++blocks;
        bytes += b.bytes;
        const glm::ivec3 e = b.hi - b.lo;
        const std::size_t cells = std::size_t(e.x) * std::size_t(e.y) * std::size_t(e.z);
        smallest = std::min(smallest, cells);
        largest = std::max(largest, cells);
      }
    std::printf("  %s: %dx%dx%d, %d frames in %zu span(s), %zu blocks of %zu to %zu cells, %.1f MiB on disk\n",
                m.name.c_str(), m.layout.dims.x, m.layout.dims.y, m.layout.dims.z, m.frames, m.spans.size(), blocks,
                smallest, largest, double(bytes) / (1 << 20));
  }
  std::printf("peak RSS %.1f MiB\n", double(peakResidentSetBytes()) / (1 << 20));
  return 0;
}

}  // namespace

Command addStoreCommand(CLI::App& tvcast) {
  struct Options {
    std::string study;
    StudyOverrides overrides;
  };
  auto o = std::make_shared<Options>();
  CLI::App* cmd = tvcast.add_subcommand("store", "open or build the study's out-of-core block store");
  cmd->add_option("STUDY.json", o->study, "the study file")->required();
  o->overrides.addTo(*cmd, {"budget", "store"});
  return {cmd, [o] { return runStore(o->study, o->overrides); }};
}

}  // namespace tvcast
