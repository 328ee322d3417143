#include "output/animation_writer.h"

#include <cstdio>
#include <nlohmann/json.hpp>
#include <stdexcept>

#include "core/atomic_file.h"
#include "core/json_object.h"
#include "core/parallel.h"
#include "output/annotation.h"
#include "output/image_io.h"
#include "output/viewer_page.h"

namespace tvcast {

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

void writeStats(const std::filesystem::path& file, const Study& study, const AnimationResult& r, int threads,
                const nlohmann::json& ranks) {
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
  if (!ranks.is_null()) j["ranks"] = ranks;  // tvcast-mpi: each rank's share and figures
  writeFileAtomically(file, j.dump(2) + "\n", "the stats file");
}
}  // namespace

std::vector<unsigned char> frameRgb8(const LoadedStudy& loaded, int f, const Image& image) {
  std::vector<unsigned char> rgb = toRgb8(image, loaded.study.output.background);
  if (loaded.study.output.annotations) annotate(rgb, image.width, image.height, frameAnnotation(loaded, f));
  return rgb;
}

AnimationWriter::AnimationWriter(const LoadedStudy& study, const AnimationOptions& options,
                                 const std::optional<std::filesystem::path>& foreignStage)
    : study_(study), options_(options), foreign_(foreignStage) {
  const Study& s = study.study;
  last_ = options.lastFrame < 0 ? study.frames() - 1 : options.lastFrame;
  if (foreign_) return;
  if (options.statsFile) checkOutputFile(*options.statsFile, "the stats file");
  if (s.output.video)
    if (const std::string why = VideoWriter::problem(*s.output.video); !why.empty())
      throw InputError(s.file.string() + ": /output/video: " + why);
  stage_ = std::make_unique<OutputStage>(options.outDir);
  const int total = last_ - options.firstFrame + 1;
  if (s.output.video && total > 0) {
    videoName_ = "animation." + s.output.video->container;
    video_ = std::make_unique<VideoWriter>(stage_->path(videoName_), *s.output.video, s.width, s.height);
    std::vector<double> durations;
    const std::vector<FrameTiming>* timing = studyTiming(study);
    for (int f = options.firstFrame; f <= last_; ++f) durations.push_back(timing ? (*timing)[std::size_t(f)].duration_s : 1.0);
    video_ms_ = VideoWriter::frameDurations_ms(*s.output.video, durations);
  }
  if (options.progress && total > 0) progressBar(0, total);
}

AnimationWriter::~AnimationWriter() = default;

std::filesystem::path AnimationWriter::stageDir() const { return foreign_ ? *foreign_ : stage_->dir(); }

void AnimationWriter::frame(int f, const Image& image) {
  std::vector<unsigned char> rgb = writeFiles(f, image);
  if (!foreign_) keep(f, std::move(rgb));
}

std::vector<unsigned char> AnimationWriter::writeFiles(int f, const Image& image) {
  char name[64];
  frameName(name, sizeof name, f, "png");
  std::vector<unsigned char> rgb = frameRgb8(study_, f, image);
  writePngRgb8(foreign_ ? *foreign_ / name : stage_->path(name), rgb, image.width, image.height);
  if (options_.floatFrames) {  // the frame as rendered, without annotations
    frameName(name, sizeof name, f, "exr");
    writeExr(foreign_ ? *foreign_ / name : stage_->path(name), image);
  }
  return rgb;
}

void AnimationWriter::keep(int f, std::vector<unsigned char> rgb) {
  if (video_) video_->add(rgb, video_ms_[std::size_t(f - options_.firstFrame)]);
  if (study_.study.output.gif) gifFrames_.push_back(std::move(rgb));
  if (options_.progress) progressBar(f - options_.firstFrame + 1, last_ - options_.firstFrame + 1);
}

void AnimationWriter::finish(const AnimationResult& result, bool framesOnDisk, const nlohmann::json& ranks) {
  if (foreign_) return;
  const Study& s = study_.study;
  if (framesOnDisk)  // the other processes' files join the stage, and feed the GIF and the video
    for (int f = options_.firstFrame; f <= last_; ++f) {
      char name[64];
      if (options_.floatFrames) {
        frameName(name, sizeof name, f, "exr");
        stage_->path(name);  // joins the stage's outputs
      }
      frameName(name, sizeof name, f, "png");
      int w = 0, h = 0;
      std::vector<unsigned char> rgb = readRgb8(stage_->path(name), w, h);
      if (w != s.width || h != s.height) throw std::runtime_error(stage_->path(name).string() + ": not the study's frame size");
      keep(f, std::move(rgb));
    }
  if (video_) video_->finish();
  if (s.output.gif) writeGif(stage_->path("animation.gif"), gifFrames_, s.width, s.height, s.output.gifFps);
  if (s.output.viewer) {
    const int fps = s.output.video ? s.output.video->fps : s.output.gifFps;
    const std::string page =
        viewerPage(viewerData(study_, options_.firstFrame, last_, fps, videoName_, options_.statsFile ? &result : nullptr));
    writeFileAtomically(stage_->path("index.html"), page, "the viewer page");
  }
  if (options_.statsFile) writeStats(*options_.statsFile, s, result, resolveThreads(s.render.threads), ranks);
  stage_->commit();
}

}  // namespace tvcast
