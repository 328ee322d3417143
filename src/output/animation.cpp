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

// The study's frame times: its first time-varying modality's, else none.
const std::vector<FrameTiming>* studyTiming(const LoadedStudy& loaded) {
  for (const auto& s : loaded.sequences)
    if (!s.isStatic()) return &s.timing();
  return nullptr;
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

// A colour bar as CSS: its colours at 17 stops and its ends' values.
nlohmann::json barJson(const ColourBar& b) {
  nlohmann::json g = nlohmann::json::array();
  for (int i = 0; i <= 16; ++i) {
    const glm::dvec3& c = b.colours[std::size_t(std::lround(i / 16.0 * double(b.colours.size() - 1)))];
    char css[64];
    std::snprintf(css, sizeof css, "rgb(%ld, %ld, %ld) %.2f%%", std::lround(std::clamp(c.x, 0.0, 1.0) * 255.0),
                  std::lround(std::clamp(c.y, 0.0, 1.0) * 255.0), std::lround(std::clamp(c.z, 0.0, 1.0) * 255.0), i * 6.25);
    g.push_back(css);
  }
  return {{"label", b.label}, {"units", b.units}, {"lo", b.lo}, {"hi", b.hi}, {"gradient", g}};
}

// What the viewer page shows of frames first..last (viewer_page.h).
nlohmann::json viewerData(const LoadedStudy& loaded, int first, int last, int fps, const std::string& video,
                          const AnimationResult* timed) {
  const Study& study = loaded.study;
  const std::vector<FrameTiming>* timing = studyTiming(loaded);
  nlohmann::json frames = nlohmann::json::array(), barSets = nlohmann::json::array();
  std::vector<std::vector<TransferFunction>> sets;
  for (int f = first; f <= last; ++f) {
    char name[64];
    frameName(name, sizeof name, f, "png");
    const std::vector<TransferFunction> tfs = loaded.transferFunctionsAt(f);
    if (sets.empty() || sets.back() != tfs) {
      sets.push_back(tfs);
      nlohmann::json set = nlohmann::json::array();
      for (const ColourBar& b : frameAnnotation(loaded, f).bars) set.push_back(barJson(b));
      barSets.push_back(set);
    }
    const FrameTiming t = timing ? (*timing)[std::size_t(f)] : FrameTiming{double(f), 1.0};
    frames.push_back({{"file", name}, {"start_s", t.start_s}, {"duration_s", t.duration_s},
                      {"label", frameTimeLabel(f, loaded.frames(), timing ? &t.start_s : nullptr)},
                      {"bars", sets.size() - 1}});
  }
  std::string modalities;
  for (const auto& m : study.modalities) modalities += (modalities.empty() ? "" : ", ") + m.name + " (" + toString(m.kind) + ")";
  char step[32];
  std::snprintf(step, sizeof step, "%g mm", study.render.step_mm);
  const nlohmann::json settings = nlohmann::json::array(
      {nlohmann::json::array({"method", toString(study.render.method) + (timed && timed->outOfCore ? ", out of core" : "")}),
       nlohmann::json::array({"modalities", modalities}),
       nlohmann::json::array({"image", std::to_string(study.width) + " x " + std::to_string(study.height) + " pixels"}),
       nlohmann::json::array({"step", step}),
       nlohmann::json::array({"compositing", study.render.compositing == Compositing::Mip ? "maximum intensity" : "emission-absorption"})});
  nlohmann::json timings = nullptr;
  if (timed) {
    timings = {{"preprocess_s", timed->preprocessSeconds}, {"frames_s", nlohmann::json::array()}};
    for (const auto& f : timed->frames) timings["frames_s"].push_back(f.seconds);
  }
  return {{"title", study.name}, {"frames", frames}, {"bars", barSets}, {"fps", fps}, {"settings", settings},
          {"video", video.empty() ? nlohmann::json(nullptr) : nlohmann::json(video)}, {"timings", timings}};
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
  if (study.output.video)
    if (const std::string why = VideoWriter::problem(*study.output.video); !why.empty())
      throw InputError(study.file.string() + ": /output/video: " + why);
  OutputStage stage(opt.outDir);
  std::vector<std::vector<unsigned char>> gifFrames;
  const int last = opt.lastFrame < 0 ? loaded.frames() - 1 : opt.lastFrame;
  const int total = last - opt.firstFrame + 1;
  std::unique_ptr<VideoWriter> video;
  std::vector<long long> video_ms;
  const std::string videoName = study.output.video ? "animation." + study.output.video->container : "";
  if (study.output.video && total > 0) {
    video = std::make_unique<VideoWriter>(stage.path(videoName), *study.output.video, study.width, study.height);
    std::vector<double> durations;
    const std::vector<FrameTiming>* timing = studyTiming(loaded);
    for (int f = opt.firstFrame; f <= last; ++f) durations.push_back(timing ? (*timing)[std::size_t(f)].duration_s : 1.0);
    video_ms = VideoWriter::frameDurations_ms(*study.output.video, durations);
  }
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
    if (video) video->add(rgb, video_ms[std::size_t(f - opt.firstFrame)]);
    if (study.output.gif) gifFrames.push_back(std::move(rgb));
    if (opt.progress) progressBar(f - opt.firstFrame + 1, total);
  };
  const AnimationResult result = renderStudyFrames(loaded, opt.firstFrame, opt.lastFrame, opt.memoryBudget, sink);
  if (video) video->finish();
  if (study.output.gif) writeGif(stage.path("animation.gif"), gifFrames, study.width, study.height, study.output.gifFps);
  if (study.output.viewer) {
    const int fps = study.output.video ? study.output.video->fps : study.output.gifFps;
    const std::string page = viewerPage(viewerData(loaded, opt.firstFrame, last, fps, videoName, opt.statsFile ? &result : nullptr));
    writeFileAtomically(stage.path("index.html"), page, "the viewer page");
  }
  if (opt.statsFile) writeStats(*opt.statsFile, study, result, resolveThreads(study.render.threads));
  stage.commit();
  return result;
}

}  // namespace tvcast
