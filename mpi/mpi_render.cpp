#include "mpi_render.h"

#include <cstdio>
#include <cstring>
#include <functional>
#include <stdexcept>

#include "mpi_context.h"
#include "mpi_store.h"
#include "output/animation.h"
#include "study/ooc_study.h"
#include "study_loader.h"

namespace tvcast::mpi {

namespace {

// Another rank failed: this one stops its frames (its own error is not the cause).
struct PeerFailed : std::runtime_error {
  PeerFailed() : std::runtime_error("another rank failed") {}
};

// What one rank does and how it went.
struct RankShare {
  int first = 0, last = -1;  // frames (inclusive); first > last: none
  int y0 = 0, y1 = 0;        // image decomposition: rows [y0, y1)
  bool failed = false;
  bool peer = false;  // stopped because another rank failed
  std::string error;
  AnimationResult result;
  StoreShare store;  // out of core: this rank's part of the store build
};

std::string describe(const RenderJob& job, int rank, const RankShare& s) {
  std::string where = "rank " + std::to_string(rank) + " (";
  if (s.first > s.last) return where + "no frames)";
  where += "frames " + std::to_string(s.first) + ".." + std::to_string(s.last);
  if (job.decomposition == Decomposition::Image) where += ", rows " + std::to_string(s.y0) + ".." + std::to_string(s.y1 - 1);
  return where + ")";
}

// The study as `tvcast render` reads it, with the job's options.
struct Prepared {
  Study study;
  AnimationOptions options;
};

Prepared prepare(const RenderJob& job) {
  Prepared p;
  p.study = job.flags.load(p.options);
  return p;
}

nlohmann::json rankJson(const RenderJob& job, int rank, const RankShare& s) {
  nlohmann::json frames = nlohmann::json::array();
  for (const auto& f : s.result.frames) frames.push_back(toJson(f));
  nlohmann::json j = {{"rank", rank}, {"first_frame", s.first}, {"last_frame", s.last},
                      {"preprocess_s", s.result.preprocessSeconds}, {"trl_s", s.result.trlSeconds},
                      {"store_s", s.result.storeSeconds}, {"store_build_s", s.store.seconds},
                      {"store_spans_encoded", s.store.spansEncoded}, {"peak_rss_bytes", peakResidentBytes()}, {"frames", frames}};
  if (job.decomposition == Decomposition::Image) j["rows"] = {s.y0, s.y1};
  return j;
}

// Runs `work`, catching what it throws into the share.
void attempt(RankShare& s, const std::function<void()>& work) {
  try {
    work();
  } catch (const PeerFailed&) {
    s.failed = s.peer = true;  // the error is the other rank's
  } catch (const std::exception& e) {
    s.failed = true;
    s.error = e.what();
  }
}

// Time decomposition: each rank its run, its frame files written into rank 0's stage.
void renderRun(const LoadedStudy& d, const AnimationOptions& opt, AnimationWriter& writer, RankShare& s, int rank) {
  if (s.first > s.last) return;
  FrameShare share;
  share.ownTrl = true;  // in core: the run's own TRL (out of core: its spans' blocks)
  s.result = renderStudyFrames(d, s.first, s.last, opt.memoryBudget,
                               [&](int f, const Image& image, const FrameStats&) {
                                 if (rank == 0) writer.writeFiles(f, image);
                                 else writer.frame(f, image);
                               },
                               share);
}

// Image decomposition: each rank its rows of every frame; rank 0 gathers them (one collective
// per frame, preceded by a check that no rank has failed).
void renderRows(const LoadedStudy& d, const AnimationOptions& opt, AnimationWriter* writer, RankShare& s, int& collectives) {
  const int width = d.study.width, height = d.study.height;
  FrameShare share;
  share.tile = FrameShare::Tile{0, s.y0, width, s.y1 - s.y0};
  Image whole(width, height);
  std::vector<char> gathered;
  s.result = renderStudyFrames(d, s.first, s.last, opt.memoryBudget,
                               [&](int f, const Image& image, const FrameStats&) {
                                 ++collectives;
                                 if (anyFailed(false)) throw PeerFailed();
                                 gatherBytes(image.pixels.data(), image.pixels.size() * sizeof(Rgba), gathered);
                                 if (!writer) return;  // rank 0 writes the whole frame
                                 std::memcpy(whole.pixels.data(), gathered.data(), whole.pixels.size() * sizeof(Rgba));
                                 writer->frame(f, whole);
                               },
                               share);
}

// Rank 0: the run's stats over the ranks (frames in order; pre-processing the slowest rank's).
AnimationResult merged(const std::vector<std::string>& ranks, const RenderJob& job, const RankShare& mine) {
  AnimationResult r = mine.result;
  if (job.decomposition == Decomposition::Image) return r;  // rank 0's frames are every frame
  r.frames.clear();
  for (const auto& text : ranks) {
    const nlohmann::json j = nlohmann::json::parse(text);
    r.preprocessSeconds = std::max(r.preprocessSeconds, j["preprocess_s"].get<double>());
    r.trlSeconds = std::max(r.trlSeconds, j["trl_s"].get<double>());
    for (const auto& f : j["frames"]) {
      FrameStats s;
      s.frame = f["frame"].get<int>();
      s.seconds = f["seconds"].get<double>();
      s.raysCast = f["rays_cast"].get<std::int64_t>();
      s.raysMissed = f["rays_missed"].get<std::int64_t>();
      s.raysUnchanged = f["rays_unchanged"].get<std::int64_t>();
      s.samples = f["samples"].get<std::int64_t>();
      r.frames.push_back(s);
    }
  }
  return r;
}

}  // namespace

std::pair<int, int> runOf(int rank, int ranks, int first, int last, int spanFrames) {
  const int n = last - first + 1;
  if (spanFrames <= 0) return {first + int(long(rank) * n / ranks), first + int(long(rank + 1) * n / ranks) - 1};
  // Whole spans: the spans meeting [first, last], rank r taking those whose first frame (clipped to
  // the range) falls in its share of the frames.
  int lo = first, hi = first - 1;
  bool any = false;
  for (int s0 = (first / spanFrames) * spanFrames; s0 <= last; s0 += spanFrames) {
    const int a = std::max(s0, first), b = std::min(s0 + spanFrames - 1, last);
    const int owner = int(long(a - first) * ranks / n);
    if (owner != rank) continue;
    if (!any) lo = a, any = true;
    hi = b;
  }
  return any ? std::pair{lo, hi} : std::pair{first, first - 1};
}

namespace {

// One rank's render: its study, share, writer and how far it got.
struct Run {
  RankShare mine;
  std::optional<Prepared> p;
  std::optional<LoadedStudy> d;
  std::unique_ptr<AnimationWriter> writer;
  int collectives = 0, frameCount = 0;
};

// Time decomposition: the frames of its 4D NIfTI sources a rank reads: its run, and out of core
// the spans it encodes into the store with the frame before them (docs/mpi.md). Image
// decomposition: every frame (nullopt). The rank's run goes into `mine` as soon as a source's
// frame count gives it, so that a rank failing on its frames is named with them.
std::optional<FrameWindow> sourceWindow(const RenderJob& job, const Prepared& p, int rank, int ranks, RankShare& mine) {
  if (job.decomposition != Decomposition::Time) return std::nullopt;
  const bool outOfCore = p.study.outOfCore || p.options.memoryBudget > 0;
  const int span = outOfCore && p.study.outOfCore ? p.study.outOfCore->spanFrames : 0;
  const AnimationOptions opt = p.options;
  FrameWindow w;
  w.framesOf = [=, &mine](int frames) {
    const int last = opt.lastFrame < 0 ? frames - 1 : std::min(opt.lastFrame, frames - 1);
    std::pair<int, int> run = runOf(rank, ranks, std::min(opt.firstFrame, last), last, span);
    std::tie(mine.first, mine.last) = run;
    const auto [s0, s1] = runOf(rank, ranks, 0, frames - 1, span);  // its share of every frame
    // Out of core also the spans it encodes, with the frame before them (as buildStoreOnRanks
    // shares them: span_frames 0 is one span of every frame).
    const auto [e0, e1] = runOf(rank, ranks, 0, frames - 1, span > 0 ? span : frames);
    if (outOfCore && e0 <= e1) {
      if (run.first > run.second) run = {std::max(e0 - 1, 0), e1};
      else run = {std::min(run.first, std::max(e0 - 1, 0)), std::max(run.second, e1)};
    }
    return WindowFrames{run.first, run.second, s0, s1};
  };
  w.combine = [](const ValueSummary& mine) {
    const std::vector<double> all = minOverRanks(
        {mine.lo, -mine.hi, mine.integral ? 1.0 : 0.0, mine.failed ? 0.0 : 1.0, -double(mine.widestType)});
    if (all[3] == 0.0 && !mine.failed) throw PeerFailed();  // another rank could not read its frames
    return ValueSummary{all[0], -all[1], all[2] != 0.0, all[3] == 0.0, int(-all[4])};
  };
  return w;
}

// 1. Every rank reads the study (its frames of it) and finds its share; rank 0 opens the output stage.
void setUp(const RenderJob& job, Run& run, int rank, int ranks) {
  run.p = prepare(job);
  const std::optional<FrameWindow> window = sourceWindow(job, *run.p, rank, ranks, run.mine);
  run.d = loadStudy(run.p->study, nullptr, window ? &*window : nullptr);
  Prepared& p = *run.p;
  const LoadedStudy& d = *run.d;
  const int last = p.options.lastFrame < 0 ? d.frames() - 1 : p.options.lastFrame;
  if (p.options.firstFrame >= d.frames() || last >= d.frames())
    throw std::runtime_error("--frames " + std::to_string(p.options.firstFrame) + ":" + std::to_string(last) +
                             " is outside the study's frames 0:" + std::to_string(d.frames() - 1));
  p.options.lastFrame = last;
  run.frameCount = last - p.options.firstFrame + 1;
  const bool outOfCore = p.study.outOfCore || p.options.memoryBudget > 0;
  RankShare& mine = run.mine;
  if (job.decomposition == Decomposition::Time) {
    const int span = outOfCore ? planOutOfCore(d, p.options.memoryBudget).options.spanFrames : 0;
    std::tie(mine.first, mine.last) = runOf(rank, ranks, p.options.firstFrame, last, span);
  } else {
    mine.first = p.options.firstFrame, mine.last = last;
    mine.y0 = int(long(rank) * p.study.height / ranks), mine.y1 = int(long(rank + 1) * p.study.height / ranks);
    if (mine.y1 <= mine.y0) throw std::runtime_error("more ranks than image rows");
  }
  if (rank != 0) return;
  AnimationOptions opt = p.options;
  opt.progress = false;
  run.writer = std::make_unique<AnimationWriter>(d, opt);
}

// 2. Out of core: the store, current or built by every rank (mpi_store.h).
bool shareStore(Run& run, int rank, int ranks) {
  if (!run.p->study.outOfCore && run.p->options.memoryBudget == 0) return true;
  const bool ok = buildStoreOnRanks(*run.d, planOutOfCore(*run.d, run.p->options.memoryBudget), rank, ranks, run.mine.store);
  if (run.mine.store.failed) {
    run.mine.failed = true;
    run.mine.error = "building the block store: " + run.mine.store.error;
  } else if (!ok) {
    run.mine.failed = run.mine.peer = true;
  }
  return ok;
}

// 3. Every rank its share, its frame files into rank 0's stage; false when any rank failed.
bool renderShare(const RenderJob& job, Run& run, int rank) {
  const std::string stage = broadcast(run.writer ? run.writer->stageDir().string() : std::string());
  attempt(run.mine, [&] {
    if (!run.writer) run.writer = std::make_unique<AnimationWriter>(*run.d, run.p->options, std::filesystem::path(stage));
    if (job.decomposition == Decomposition::Time) renderRun(*run.d, run.p->options, *run.writer, run.mine, rank);
    else renderRows(*run.d, run.p->options, rank == 0 ? run.writer.get() : nullptr, run.mine, run.collectives);
  });
  // A rank whose own error came between the image decomposition's per-frame checks answers the
  // check the others wait in (a rank stopped by such a check has answered it already).
  if (job.decomposition == Decomposition::Image && run.mine.failed && !run.mine.peer && run.collectives < run.frameCount)
    anyFailed(true);
  return !anyFailed(run.mine.failed);
}

// 4. What went wrong, named by rank; or rank 0 finishes and commits.
int finish(const RenderJob& job, Run& run, bool ok, int rank, int ranks) {
  const RankShare& mine = run.mine;
  const std::vector<std::string> errors = gather(mine.error.empty() ? std::string() : describe(job, rank, mine) + ": " + mine.error);
  const std::vector<std::string> stats = gather(ok ? rankJson(job, rank, mine).dump() : std::string());
  if (!ok) {
    if (rank == 0)
      for (const auto& e : errors)
        if (!e.empty()) std::fprintf(stderr, "tvcast-mpi: error: %s\n", e.c_str());
    return 1;
  }
  if (rank != 0) return 0;
  try {
    nlohmann::json perRank = nlohmann::json::array();
    for (const auto& s : stats) perRank.push_back(nlohmann::json::parse(s));
    run.writer->finish(merged(stats, job, mine), job.decomposition == Decomposition::Time, perRank);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "tvcast-mpi: error: rank 0 (writing the outputs): %s\n", e.what());
    return 1;
  }
  std::printf("%s: %d frames with %s on %d ranks (%s decomposition) -> %s\n", run.p->study.name.c_str(), run.frameCount,
              toString(run.p->study.render.method).c_str(), ranks, job.decomposition == Decomposition::Time ? "time" : "image",
              run.p->options.outDir.string().c_str());
  return 0;
}

}  // namespace

int renderOnRanks(const RenderJob& job) {
  const int rank = worldRank(), ranks = worldSize();
  Run run;
  attempt(run.mine, [&] { setUp(job, run, rank, ranks); });
  const bool ok = !anyFailed(run.mine.failed) && shareStore(run, rank, ranks) && renderShare(job, run, rank);
  return finish(job, run, ok, rank, ranks);
}

}  // namespace tvcast::mpi
