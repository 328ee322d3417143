#include "mpi_batch.h"

#include <algorithm>
#include <cstdio>
#include <numeric>

#include "command_line.h"
#include "core/json_object.h"
#include "mpi_context.h"
#include "nifti_loader.h"
#include "output/animation.h"
#include "render/render_settings.h"
#include "study_loader.h"

namespace tvcast::mpi {

namespace {

// A study's work, roughly: its sources' voxels times frames, and its pixels times frames, read
// from the study file and the NIfTI headers only (0 when the study cannot be read: it fails fast).
double studyCost(const std::string& file) {
  try {
    const Study s = Study::load(file);
    double voxelFrames = 0;
    int frames = 1;
    for (const auto& m : s.modalities) {
      double v = 1e6, f = 1;
      if (m.source.contains("nifti") && m.source["nifti"].is_string()) {
        const NiftiHeader h = readNiftiHeader(s.resolve(m.source["nifti"].get<std::string>()));
        v = double(h.dims.count()), f = h.frames;
      } else if (m.source.contains("phantom")) {
        const double side = m.source.value("size", 100.0);
        v = side * side * side, f = m.source.value("frames", 10.0);
      }
      voxelFrames += v * f;
      frames = std::max(frames, int(f));
    }
    return voxelFrames + double(s.width) * double(s.height) * frames;
  } catch (const std::exception&) {
    return 0;
  }
}

std::string renderOne(const BatchJob& job, const std::string& file) {
  try {
    Study study = Study::load(file);
    if (job.method) study.render.method = methodNamed(*job.method, "--method");
    if (job.threads) study.render.threads = *job.threads;
    if (job.noGif) study.output.gif = false;
    AnimationOptions opt;
    opt.outDir = job.out ? std::filesystem::path(*job.out) / study.name
                 : study.output.dir ? study.resolve(*study.output.dir) : std::filesystem::path("out") / study.name;
    const AnimationResult r = renderAnimation(loadStudy(study), opt);
    std::printf("rank %d: %s: %zu frames -> %s\n", worldRank(), study.name.c_str(), r.frames.size(), opt.outDir.c_str());
    std::fflush(stdout);
    return "";
  } catch (const std::exception& e) {
    return e.what();
  }
}

}  // namespace

std::vector<int> planBatch(const std::vector<double>& costs, int ranks) {
  std::vector<std::size_t> order(costs.size());
  std::iota(order.begin(), order.end(), 0);
  std::stable_sort(order.begin(), order.end(), [&](std::size_t a, std::size_t b) { return costs[a] > costs[b]; });
  std::vector<double> load(std::size_t(ranks), 0.0);
  std::vector<int> owner(costs.size(), 0);
  for (std::size_t i : order) {
    const auto r = std::size_t(std::min_element(load.begin(), load.end()) - load.begin());
    owner[i] = int(r);
    load[r] += std::max(costs[i], 1.0);
  }
  return owner;
}

int batchOnRanks(const BatchJob& job) {
  const int rank = worldRank(), ranks = worldSize();
  std::vector<double> costs;
  for (const auto& s : job.studies) costs.push_back(studyCost(s));
  const std::vector<int> owner = planBatch(costs, ranks);
  // Studies largest first within the rank too.
  std::vector<std::size_t> mine;
  for (std::size_t i = 0; i < job.studies.size(); ++i)
    if (owner[i] == rank) mine.push_back(i);
  std::stable_sort(mine.begin(), mine.end(), [&](std::size_t a, std::size_t b) { return costs[a] > costs[b]; });
  std::string errors;
  for (std::size_t i : mine)
    if (const std::string e = renderOne(job, job.studies[i]); !e.empty())
      errors += "rank " + std::to_string(rank) + " (study " + job.studies[i] + "): " + e + "\n";
  const std::vector<std::string> all = gather(errors);
  const bool failed = anyFailed(!errors.empty());
  if (rank == 0)
    for (const auto& e : all) std::fputs(e.empty() ? "" : ("tvcast-mpi: error: " + e).c_str(), stderr);
  return failed ? 1 : 0;
}

}  // namespace tvcast::mpi
