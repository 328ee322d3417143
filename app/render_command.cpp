// tvcast render STUDY.json: the study's animation, frame files and GIF, in core or out of core.
#include <unistd.h>

#include <cstdio>
#include <memory>

#include "command_line.h"
#include "output/animation.h"
#include "study_loader.h"

namespace tvcast {

namespace {

struct RenderOptions {
  std::string study;
  std::optional<std::string> method, out, frames, stats, video;
  bool floatFrames = false, noGif = false, viewer = false;
  StudyOverrides overrides;
};

// --frames A:B (inclusive, 0-based).
void applyFrames(const std::string& frames, AnimationOptions& opt) {
  const auto c = frames.find(':');
  if (c == std::string::npos) throw UsageError("--frames: expected A:B, got '" + frames + "'");
  opt.firstFrame = wholeNumber(frames.substr(0, c), "--frames", "A:B", frames);
  opt.lastFrame = wholeNumber(frames.substr(c + 1), "--frames", "A:B", frames);
  if (opt.firstFrame < 0 || opt.lastFrame < opt.firstFrame) throw UsageError("--frames: expected 0 <= A <= B");
}

int runRender(const RenderOptions& o) {
  Study study = Study::load(o.study);
  if (o.method) study.render.method = methodNamed(*o.method, "--method");
  AnimationOptions opt;
  opt.memoryBudget = o.overrides.applyTo(study);
  if (o.noGif) study.output.gif = false;
  if (o.video) {
    if (!study.output.video) study.output.video = VideoSpec{};
    study.output.video->container = *o.video;
  }
  if (o.viewer) study.output.viewer = true;
  if (o.frames) applyFrames(*o.frames, opt);
  opt.floatFrames = o.floatFrames || study.output.floatFrames;
  if (o.stats) opt.statsFile = *o.stats;
  opt.outDir = o.out ? std::filesystem::path(*o.out)
                     : study.output.dir ? study.resolve(*study.output.dir) : std::filesystem::path("out") / study.name;
  opt.progress = ::isatty(2);

  const LoadedStudy d = loadStudy(study);
  const AnimationResult r = renderAnimation(d, opt);
  double total = r.preprocessSeconds;
  for (const auto& f : r.frames) total += f.seconds;
  std::printf("%s: %zu frames with %s%s in %.3f s (pre-processing %.3f s) -> %s\n", study.name.c_str(), r.frames.size(),
              toString(study.render.method).c_str(), r.outOfCore ? " out of core" : "", total, r.preprocessSeconds,
              opt.outDir.string().c_str());
  return 0;
}

}  // namespace

Command addRenderCommand(CLI::App& tvcast) {
  auto o = std::make_shared<RenderOptions>();
  CLI::App* cmd = tvcast.add_subcommand("render", "render the study's animation");
  cmd->add_option("STUDY.json", o->study, "the study file")->required();
  cmd->add_option("--method", o->method, "bf-sl1 | bf-sl2 | coh-sl1 | coh-sl2 | coh-sl3 | simul (default: the study's)")
      ->type_name("M");
  cmd->add_option("--out", o->out, "output folder (default: the study's output.dir, else out/<study name>)")->type_name("DIR");
  cmd->add_option("--frames", o->frames, "render frames A..B, inclusive, 0-based (default: all)")->type_name("A:B");
  cmd->add_flag("--float", o->floatFrames, "also write float frames (EXR) for accuracy work");
  cmd->add_option("--stats", o->stats, "write per-frame statistics as JSON")->type_name("FILE");
  cmd->add_flag("--no-gif", o->noGif, "do not write animation.gif");
  cmd->add_option("--video", o->video, "also write animation.mp4 (H.264) or animation.webm (VP9)")
      ->type_name("mp4|webm")->check(CLI::IsMember({"mp4", "webm"}));
  cmd->add_flag("--viewer", o->viewer, "also write index.html, a page that plays the frames");
  o->overrides.addTo(*cmd, {"size", "threads", "budget", "store", "simd"});
  cmd->footer("outputs: DIR/frame_0000.png ..., DIR/animation.gif, and as asked DIR/animation.mp4 or .webm and "
              "DIR/index.html; written together, or not at all.");
  return {cmd, [o] { return runRender(*o); }};
}

}  // namespace tvcast
