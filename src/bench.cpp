#include "bench.h"

#include <bit>
#include <chrono>
#include <cstdio>
#include <ctime>
#include <fstream>
#include <sstream>
#include <thread>

#include "animation.h"
#include "parallel.h"
#include "renderer.h"

namespace tvcast {

namespace {
using Clock = std::chrono::steady_clock;
double since(Clock::time_point t) { return std::chrono::duration<double>(Clock::now() - t).count(); }

// A hash of the frame's bits, 32 at a time (FNV-1a style): equal frames, equal hashes.
std::uint64_t hashImage(const Image& im) {
  std::uint64_t h = 1469598103934665603ull;
  for (const Rgba& p : im.pixels)
    for (float c : {p.r, p.g, p.b, p.a}) h = (h ^ std::bit_cast<std::uint32_t>(c)) * 1099511628211ull;
  return h;
}

Sequence materialize(const Sequence& s) {
  std::vector<Volume> frames;
  for (int f = 0; f < s.frameCount(); ++f) frames.push_back(s.frame(f));
  Sequence m = Sequence::fromFrames(s.name(), std::move(frames), s.timing());
  m.setValueRange(s.valueRange());
  return m;
}
}  // namespace

BenchResult runBench(const LoadedStudy& loaded, const BenchOptions& opt) {
  const Study& study = loaded.study;
  LoadedStudy inMemory = loaded;
  for (auto& s : inMemory.sequences) s = materialize(s);
  glm::dvec3 lo, hi;
  worldBounds(inMemory.sequences, lo, hi);
  const Camera camera = fitCamera(study.camera, lo, hi, study.width, study.height);

  BenchResult out;
  out.study = study.name;
  out.width = study.width;
  out.height = study.height;
  out.frames = inMemory.frames();
  out.threads = resolveThreads(study.render.threads);
  const auto t0 = Clock::now();
  const Scene data = inMemory.makeScene();
  out.trl_s = since(t0);

  std::vector<Method> methods{Method::BfSl1};
  for (Method m : opt.methods)
    if (m != Method::BfSl1) methods.push_back(m);
  std::vector<std::uint64_t> reference;
  for (Method m : methods) {
    MethodTiming best;
    for (int rep = 0; rep < std::max(1, opt.repeat); ++rep) {
      RenderSettings rs = study.render;
      rs.method = m;
      MethodTiming run;
      run.method = m;
      auto renderer = makeRenderer(data, camera, rs);
      const auto p0 = Clock::now();
      renderer->preprocess();
      run.preprocess_s = out.trl_s + since(p0);
      std::vector<std::uint64_t> hashes;
      renderer->render(0, out.frames - 1, [&](int, const Image& image, const FrameStats& stats) {
        run.frames.push_back(stats);
        hashes.push_back(hashImage(image));
      });
      if (m == Method::BfSl1 && reference.empty()) reference = hashes;
      run.identical = hashes == reference;
      run.firstFrame_s = run.frames.front().seconds;
      double next = 0;
      for (std::size_t f = 1; f < run.frames.size(); ++f) next += run.frames[f].seconds;
      run.nextFrames_s = run.frames.size() > 1 ? next / double(run.frames.size() - 1) : 0.0;
      run.total_s = run.preprocess_s + run.firstFrame_s + next;
      if (rep == 0 || run.total_s < best.total_s) best = run;
      if (!run.identical) best.identical = false;
    }
    out.methods.push_back(best);
  }
  for (auto& m : out.methods) m.gain = m.total_s / out.methods.front().total_s;
  return out;
}

nlohmann::json BenchResult::toJson() const {
  nlohmann::json j;
  j["study"] = study;
  j["width"] = width;
  j["height"] = height;
  j["frames"] = frames;
  j["threads"] = threads;
  j["trl_s"] = trl_s;
  j["machine"] = machineInfo();
  for (const auto& m : methods) {
    nlohmann::json r;
    r["method"] = toString(m.method);
    r["preprocess_s"] = m.preprocess_s;
    r["first_frame_s"] = m.firstFrame_s;
    r["next_frames_s"] = m.nextFrames_s;
    r["total_s"] = m.total_s;
    r["gain"] = m.gain;
    r["identical_to_bf_sl1"] = m.identical;
    for (const auto& f : m.frames) r["per_frame"].push_back(tvcast::toJson(f));
    j["methods"].push_back(r);
  }
  return j;
}

std::string BenchResult::table() const {
  std::ostringstream s;
  char line[256];
  std::snprintf(line, sizeof line, "%s: %dx%d, %d frames, %d threads, TRL built in %.3f s\n", study.c_str(), width,
                height, frames, threads, trl_s);
  s << line;
  s << "Method    PP (s)  First fr. (s)  next fr. (s)  gain   skipped rays  samples      = BF-SL1\n";
  for (const auto& m : methods) {
    double cast = 0, all = 0, samples = 0;
    for (const auto& f : m.frames) {
      cast += double(f.raysCast);
      all += double(f.raysCast + f.raysMissed + f.raysUnchanged);
      samples += double(f.samples);
    }
    std::snprintf(line, sizeof line, "%-8s  %6.3f  %13.4f  %12.4f  %5.3f  %11.1f%%  %11.0f  %s\n",
                  toString(m.method).c_str(), m.preprocess_s, m.firstFrame_s, m.nextFrames_s, m.gain,
                  all > 0 ? 100.0 * (1.0 - cast / all) : 0.0, samples, m.identical ? "yes" : "NO");
    s << line;
  }
  return s.str();
}

nlohmann::json machineInfo() {
  nlohmann::json j;
  std::ifstream cpu("/proc/cpuinfo");
  std::string l;
  while (std::getline(cpu, l))
    if (l.rfind("model name", 0) == 0) {
      j["cpu"] = l.substr(l.find(':') + 2);
      break;
    }
  j["cores"] = std::thread::hardware_concurrency();
  const std::time_t now = std::time(nullptr);
  char date[32];
  std::strftime(date, sizeof date, "%Y-%m-%d", std::gmtime(&now));
  j["date"] = date;
  return j;
}

}  // namespace tvcast
