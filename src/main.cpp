// tvcast: ray-casting time-varying multimodal volumes with frame-to-frame coherence.
#include <unistd.h>

#include <cstdio>
#include <cstring>
#include <exception>
#include <iostream>
#include <optional>
#include <string>
#include <vector>

#include "animation.h"
#include "json_object.h"
#include "modality_presets.h"
#include "source_loader.h"
#include "study.h"

namespace {

using namespace tvcast;

const char* kUsage = R"(tvcast — ray-casting time-varying multimodal volumes with frame-to-frame coherence

usage:
  tvcast render STUDY.json [options]   render the study's animation
  tvcast --help | --version

render options:
  --method M        bf-sl1 | bf-sl2 (default: the study's render.method)
  --out DIR         output folder (default: the study's output.dir, else out/<study name>)
  --size WxH        image size in pixels (default: the study's, else 800x800)
  --frames A:B      render frames A..B, inclusive, 0-based (default: all)
  --threads N       worker threads, 0 = all cores (default: the study's, else 0)
  --float           also write float frames (EXR) for accuracy work
  --stats FILE      write per-frame statistics as JSON
  --no-gif          do not write animation.gif

outputs: DIR/frame_0000.png ... and DIR/animation.gif; written together, or not at all.
)";

struct UsageError : std::runtime_error {
  using std::runtime_error::runtime_error;
};

int parseInt(const std::string& flag, const std::string& s) {
  try {
    std::size_t used = 0;
    const long v = std::stol(s, &used);
    if (used != s.size() || v < INT32_MIN || v > INT32_MAX) throw std::invalid_argument(s);
    return int(v);
  } catch (const std::exception&) {
    throw UsageError(flag + ": expected an integer, got '" + s + "'");
  }
}

int render(const std::vector<std::string>& args) {
  std::optional<std::string> studyPath;
  Study study;
  std::optional<std::string> method, out, size, frames, threads, stats;
  bool floatFrames = false, noGif = false;
  for (std::size_t i = 0; i < args.size(); ++i) {
    const std::string& a = args[i];
    auto value = [&](std::optional<std::string>& dst) {
      if (i + 1 >= args.size()) throw UsageError(a + ": missing value");
      dst = args[++i];
    };
    if (a == "--method") value(method);
    else if (a == "--out") value(out);
    else if (a == "--size") value(size);
    else if (a == "--frames") value(frames);
    else if (a == "--threads") value(threads);
    else if (a == "--stats") value(stats);
    else if (a == "--float") floatFrames = true;
    else if (a == "--no-gif") noGif = true;
    else if (!a.empty() && a[0] == '-') throw UsageError("unknown option " + a);
    else if (studyPath) throw UsageError("more than one study given: " + *studyPath + ", " + a);
    else studyPath = a;
  }
  if (!studyPath) throw UsageError("render: no study file given");
  study = Study::load(*studyPath);

  if (method && !parseMethod(*method, study.render.method))
    throw UsageError("--method: unknown method '" + *method + "' (bf-sl1, bf-sl2)");
  if (size) {
    const auto x = size->find('x');
    if (x == std::string::npos) throw UsageError("--size: expected WxH, got '" + *size + "'");
    study.width = parseInt("--size", size->substr(0, x));
    study.height = parseInt("--size", size->substr(x + 1));
    if (study.width < 1 || study.height < 1 || study.width > kMaxImageSide || study.height > kMaxImageSide)
      throw UsageError("--size: each side must be in [1, " + std::to_string(kMaxImageSide) + "]");
  }
  if (threads) {
    study.render.threads = parseInt("--threads", *threads);
    if (study.render.threads < 0 || study.render.threads > 1024) throw UsageError("--threads: expected 0..1024");
  }
  if (noGif) study.output.gif = false;
  AnimationOptions opt;
  if (frames) {
    const auto c = frames->find(':');
    if (c == std::string::npos) throw UsageError("--frames: expected A:B, got '" + *frames + "'");
    opt.firstFrame = parseInt("--frames", frames->substr(0, c));
    opt.lastFrame = parseInt("--frames", frames->substr(c + 1));
    if (opt.firstFrame < 0 || opt.lastFrame < opt.firstFrame) throw UsageError("--frames: expected 0 <= A <= B");
  }
  opt.floatFrames = floatFrames || study.output.floatFrames;
  if (stats) opt.statsFile = *stats;
  opt.outDir = out ? std::filesystem::path(*out)
                   : study.output.dir ? study.resolve(*study.output.dir) : std::filesystem::path("out") / study.name;
  opt.progress = ::isatty(2);

  // Load every modality before writing anything.
  std::vector<Sequence> sequences;
  std::vector<TransferFunction> tfs;
  for (const auto& m : study.modalities) {
    sequences.push_back(loadSource(study, m));
    tfs.push_back(m.transferFunction.over(presetTransferFunction(m.kind, sequences.back().valueRange())));
  }
  const AnimationResult r = renderAnimation(study, sequences, tfs, opt);
  double total = r.preprocessSeconds;
  for (const auto& f : r.frames) total += f.seconds;
  std::printf("%s: %zu frames with %s in %.3f s (pre-processing %.3f s) -> %s\n", study.name.c_str(), r.frames.size(),
              toString(study.render.method).c_str(), total, r.preprocessSeconds, opt.outDir.string().c_str());
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  std::vector<std::string> args(argv + 1, argv + argc);
  try {
    if (args.empty() || args[0] == "--help" || args[0] == "-h" || args[0] == "help") {
      std::fputs(kUsage, args.empty() ? stderr : stdout);
      return args.empty() ? 2 : 0;
    }
    if (args[0] == "--version") {
      std::printf("tvcast %s\n", TVCAST_VERSION);
      return 0;
    }
    if (args[0] == "render") return render({args.begin() + 1, args.end()});
    throw UsageError("unknown command '" + args[0] + "' (see tvcast --help)");
  } catch (const UsageError& e) {
    std::fprintf(stderr, "tvcast: %s\n", e.what());
    return 2;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "tvcast: error: %s\n", e.what());
    return 1;
  }
}
