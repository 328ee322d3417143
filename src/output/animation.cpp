#include "output/animation.h"

#include <chrono>
#include <cstdio>
#include <fstream>
#include <nlohmann/json.hpp>
#include <stdexcept>

#include <sstream>

#include "core/atomic_file.h"
#include "core/parallel.h"
#include "output/annotation.h"
#include "output/image_io.h"
#include "output/output_stage.h"
#include "output/view_segments.h"
#include "render/index_ray.h"
#include "render/renderer.h"
#include "study/ooc_study.h"

namespace tvcast {

void worldBounds(const std::vector<Sequence>& seqs, glm::dvec3& lo, glm::dvec3& hi) {
  lo = glm::dvec3(std::numeric_limits<double>::infinity());
  hi = -lo;
  for (const auto& s : seqs) {
    const Box w = gridBox(s.dims()).transformed(s.worldFromIndex());
    lo = glm::min(lo, w.lo);
    hi = glm::max(hi, w.hi);
  }
}

namespace {
// Frame f's annotation: the study's name, the frame's time (its first time-varying modality's
// timing) and the colour bars of the transfer functions in effect at f.
FrameAnnotation frameAnnotation(const LoadedStudy& loaded, int f) {
  FrameAnnotation a;
  a.title = loaded.study.name;
  const Sequence* timed = nullptr;
  for (const auto& s : loaded.sequences)
    if (!s.isStatic()) {
      timed = &s;
      break;
    }
  const int frames = loaded.frames();
  if (timed && f < int(timed->timing().size())) a.time = frameTimeLabel(f, frames, &timed->timing()[std::size_t(f)].start_s);
  else if (frames > 1) a.time = frameTimeLabel(f, frames, nullptr);
  const std::vector<TransferFunction> tfs = loaded.transferFunctionsAt(f);
  for (std::size_t m = 0; m < tfs.size(); ++m) {
    a.bars.push_back(ColourBar::of(loaded.study.modalities[m].name, tfs[m]));
    a.bars.back().units = loaded.sequences[m].units();
  }
  return a;
}

void frameName(char* buf, std::size_t n, int frame, const char* ext) {
  std::snprintf(buf, n, "frame_%04d.%s", frame, ext);
}

void progressBar(int done, int total) {
  const int width = 30, fill = total > 0 ? done * width / total : width;
  std::fprintf(stderr, "\r[%.*s%*s] %d/%d frames", fill, "##############################", width - fill, "", done,
               total);
  if (done == total) std::fprintf(stderr, "\n");
  std::fflush(stderr);
}

void writeStats(const std::filesystem::path& file, const Study& study, const AnimationResult& r, int threads) {
  nlohmann::json j;
  j["study"] = study.file.string();
  j["method"] = toString(study.render.method);
  j["threads"] = threads;
  j["width"] = study.width;
  j["height"] = study.height;
  j["preprocess_s"] = r.preprocessSeconds;
  j["trl_s"] = r.trlSeconds;
  if (r.outOfCore) {
    j["out_of_core"] = true;
    j["store_s"] = r.storeSeconds;
    j["peak_resident_bytes"] = r.peakResidentBytes;
  }
  double total = r.preprocessSeconds;
  j["frames"] = nlohmann::json::array();
  for (const auto& f : r.frames) {
    j["frames"].push_back(toJson(f));
    total += f.seconds;
  }
  j["total_s"] = total;
  writeFileAtomically(file, j.dump(2) + "\n", "the stats file");
}
}  // namespace

std::vector<unsigned char> frameRgb8(const LoadedStudy& loaded, int f, const Image& image) {
  std::vector<unsigned char> rgb = toRgb8(image, loaded.study.output.background);
  if (loaded.study.output.annotations) annotate(rgb, image.width, image.height, frameAnnotation(loaded, f));
  return rgb;
}

AnimationResult renderStudyFrames(const LoadedStudy& loaded, int first, int last, std::size_t memoryBudget,
                                  const FrameSink& sink) {
  const Study& study = loaded.study;
  const int frames = loaded.frames();
  if (last < 0) last = frames - 1;
  if (first < 0 || last >= frames || first > last)
    throw std::runtime_error("--frames " + std::to_string(first) + ":" + std::to_string(last) +
                             " is outside the study's frames 0:" + std::to_string(frames - 1));
  glm::dvec3 lo, hi;
  worldBounds(loaded.sequences, lo, hi);
  const Camera camera = fitCamera(study.camera, lo, hi, study.width, study.height);
  AnimationResult result;
  const FrameSink counted = [&](int f, const Image& image, const FrameStats& stats) {
    result.frames.push_back(stats);
    sink(f, image, stats);
  };
  if (study.outOfCore || memoryBudget > 0) {
    result.outOfCore = true;
    const OutOfCorePlan plan = planOutOfCore(loaded, memoryBudget);
    auto t0 = std::chrono::steady_clock::now();
    std::ostringstream log;
    auto store = openOrBuildStore(loaded, plan, &log);
    std::fputs(log.str().c_str(), stderr);
    result.storeSeconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    t0 = std::chrono::steady_clock::now();
    auto renderer = makeOutOfCoreRenderer(loaded, store, camera, study.render, plan.memoryBudget);
    renderer->preprocess();
    result.preprocessSeconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    renderer->render(first, last, wallClockFrames(counted, std::chrono::steady_clock::now()));
    result.peakResidentBytes = renderer->peakResidentBytes();
  } else {
    const auto t0 = std::chrono::steady_clock::now();
    const Scene scene = loaded.makeScene();
    result.trlSeconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    result.preprocessSeconds = result.trlSeconds;
    const std::vector<ViewSegment> segments = viewSegments(loaded, camera, first, last);
    renderSegments(scene, segments, study.render, counted, result.preprocessSeconds);
  }
  return result;
}

AnimationResult renderAnimation(const LoadedStudy& loaded, const AnimationOptions& opt) {
  const Study& study = loaded.study;
  if (opt.statsFile) checkOutputFile(*opt.statsFile, "the stats file");
  OutputStage stage(opt.outDir);
  std::vector<std::vector<unsigned char>> gifFrames;
  const int last = opt.lastFrame < 0 ? loaded.frames() - 1 : opt.lastFrame;
  const int total = last - opt.firstFrame + 1;
  if (opt.progress && total > 0) progressBar(0, total);
  const FrameSink sink = [&](int f, const Image& image, const FrameStats&) {
    char name[64];
    frameName(name, sizeof name, f, "png");
    std::vector<unsigned char> rgb = frameRgb8(loaded, f, image);
    writePngRgb8(stage.path(name), rgb, image.width, image.height);
    if (opt.floatFrames) {  // the frame as rendered, without annotations
      frameName(name, sizeof name, f, "exr");
      writeExr(stage.path(name), image);
    }
    if (study.output.gif) gifFrames.push_back(std::move(rgb));
    if (opt.progress) progressBar(f - opt.firstFrame + 1, total);
  };
  const AnimationResult result = renderStudyFrames(loaded, opt.firstFrame, opt.lastFrame, opt.memoryBudget, sink);
  if (study.output.gif) writeGif(stage.path("animation.gif"), gifFrames, study.width, study.height, study.output.gifFps);
  if (opt.statsFile) writeStats(*opt.statsFile, study, result, resolveThreads(study.render.threads));
  stage.commit();
  return result;
}

}  // namespace tvcast
