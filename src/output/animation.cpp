#include "output/animation.h"

#include <chrono>
#include <cstdio>
#include <fstream>
#include <nlohmann/json.hpp>
#include <stdexcept>

#include <sstream>

#include "core/atomic_file.h"
#include "core/json_object.h"
#include "core/parallel.h"
#include "core/seconds_since.h"
#include "output/annotation.h"
#include "output/image_io.h"
#include "output/output_stage.h"
#include "output/video_writer.h"
#include "output/view_segments.h"
#include "output/viewer_page.h"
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

AnimationResult renderStudyFrames(const LoadedStudy& loaded, int first, int last, std::size_t memoryBudget,
                                  const FrameSink& sink, const FrameShare& share) {
  const Study& study = loaded.study;
  const int frames = loaded.frames();
  if (last < 0) last = frames - 1;
  if (first < 0 || last >= frames || first > last)
    throw std::runtime_error("--frames " + std::to_string(first) + ":" + std::to_string(last) +
                             " is outside the study's frames 0:" + std::to_string(frames - 1));
  glm::dvec3 lo, hi;
  worldBounds(loaded.sequences, lo, hi);
  Camera camera = fitCamera(study.camera, lo, hi, study.width, study.height);
  if (share.tile) camera = camera.tile(share.tile->x, share.tile->y, share.tile->w, share.tile->h);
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
    result.storeSeconds = secondsSince(t0);
    t0 = std::chrono::steady_clock::now();
    auto renderer = makeOutOfCoreRenderer(loaded, store, camera, study.render, plan.memoryBudget);
    renderer->preprocess();
    result.preprocessSeconds = secondsSince(t0);
    renderer->render(first, last, wallClockFrames(counted, std::chrono::steady_clock::now()));
    result.peakResidentBytes = renderer->peakResidentBytes();
  } else {
    // ownTrl: frames first..last rendered as frames 0..last - first of a study of them alone, with
    // the whole study's view segments (cameras, transfer-function cuts) shifted into it.
    const int offset = share.ownTrl ? first : 0;
    const auto t0 = std::chrono::steady_clock::now();
    const Scene scene = share.ownTrl ? loaded.window(first, last).makeScene() : loaded.makeScene();
    result.trlSeconds = secondsSince(t0);
    result.preprocessSeconds = result.trlSeconds;
    std::vector<ViewSegment> segments = viewSegments(loaded, camera, first, last);
    for (auto& seg : segments) seg.first -= offset, seg.last -= offset;
    renderSegments(scene, segments, study.render, [&](int f, const Image& image, const FrameStats& stats) {
      FrameStats s = stats;
      s.frame = f + offset;
      counted(f + offset, image, s);
    }, result.preprocessSeconds);
  }
  return result;
}

AnimationResult renderAnimation(const LoadedStudy& loaded, const AnimationOptions& opt) {
  AnimationWriter writer(loaded, opt);
  const AnimationResult result = renderStudyFrames(loaded, opt.firstFrame, opt.lastFrame, opt.memoryBudget,
                                                   [&](int f, const Image& image, const FrameStats&) { writer.frame(f, image); });
  writer.finish(result);
  return result;
}

}  // namespace tvcast
