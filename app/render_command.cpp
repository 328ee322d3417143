// tvcast render STUDY.json: the study's animation, frame files and GIF, in core or out of core.
#include <unistd.h>

#include <cstdio>
#include <memory>

#include "command_line.h"
#include "output/animation.h"
#include "study_loader.h"

namespace tvcast {

namespace {

// --frames A:B (inclusive, 0-based).
void applyFrames(const std::string& frames, AnimationOptions& opt) {
  const auto c = frames.find(':');
  if (c == std::string::npos) throw UsageError("--frames: expected A:B, got '" + frames + "'");
  opt.firstFrame = wholeNumber(frames.substr(0, c), "--frames", "A:B", frames);
  opt.lastFrame = wholeNumber(frames.substr(c + 1), "--frames", "A:B", frames);
  if (opt.firstFrame < 0 || opt.lastFrame < opt.firstFrame) throw UsageError("--frames: expected 0 <= A <= B");
}

int runRender(const RenderFlags& o) {
  AnimationOptions opt;
  const Study study = o.load(opt);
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

Study RenderFlags::load(AnimationOptions& opt) const {
  Study s = Study::load(study);
  if (method) s.render.method = methodNamed(*method, "--method");
  opt.memoryBudget = overrides.applyTo(s);
  if (noGif) s.output.gif = false;
  if (video) {
    if (!s.output.video) s.output.video = VideoSpec{};
    s.output.video->container = *video;
  }
  if (viewer) s.output.viewer = true;
  if (frames) applyFrames(*frames, opt);
  opt.floatFrames = floatFrames || s.output.floatFrames;
  if (stats) opt.statsFile = *stats;
  opt.outDir = out ? std::filesystem::path(*out) : s.output.dir ? s.resolve(*s.output.dir) : std::filesystem::path("out") / s.name;
  return s;
}

void RenderFlags::addTo(CLI::App& cmd) {
  cmd.add_option("STUDY.json", study, "the study file")->required();
  cmd.add_option("--method", method, "bf-sl1 | bf-sl2 | coh-sl1 | coh-sl2 | coh-sl3 | simul (default: the study's)")
      ->type_name("M");
  cmd.add_option("--out", out, "output folder (default: the study's output.dir, else out/<study name>)")->type_name("DIR");
  cmd.add_option("--frames", frames, "render frames A..B, inclusive, 0-based (default: all)")->type_name("A:B");
  cmd.add_flag("--float", floatFrames, "also write float frames (EXR) for accuracy work");
  cmd.add_option("--stats", stats, "write per-frame statistics as JSON")->type_name("FILE");
  cmd.add_flag("--no-gif", noGif, "do not write animation.gif");
  cmd.add_option("--video", video, "also write animation.mp4 (H.264) or animation.webm (VP9)")
      ->type_name("mp4|webm")->check(CLI::IsMember({"mp4", "webm"}));
  cmd.add_flag("--viewer", viewer, "also write index.html, a page that plays the frames");
  overrides.addTo(cmd, {"size", "threads", "budget", "store", "simd"});
}

Command addRenderCommand(CLI::App& tvcast) {
  auto o = std::make_shared<RenderFlags>();
  CLI::App* cmd = tvcast.add_subcommand("render", "render the study's animation");
  o->addTo(*cmd);
  cmd->footer("outputs: DIR/frame_0000.png ..., DIR/animation.gif, and as asked DIR/animation.mp4 or .webm and "
              "DIR/index.html; written together, or not at all.");
  return {cmd, [o] { return runRender(*o); }};
}

}  // namespace tvcast
