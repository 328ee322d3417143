#include "bench.h"

#include <sys/mman.h>

#include <bit>
#include <chrono>
#include <cstdio>
#include <cstring>
#include <ctime>
#include <fstream>
#include <sstream>
#include <thread>

#include "core/large_allocator.h"
#include "core/parallel.h"
#include "core/seconds_since.h"
#include "output/animation.h"
#include "output/view_segments.h"
#include "render/brute_force_renderer.h"
#include "render/renderer.h"
#include "render/sample_kernel.h"

namespace tvcast {

namespace {
using Clock = std::chrono::steady_clock;

}  // namespace

// The frame's bits, 32 at a time (FNV-1a style).
std::uint64_t imageHash(const Image& im) {
  std::uint64_t h = 1469598103934665603ull;
  for (const Rgba& p : im.pixels)
    for (float c : {p.r, p.g, p.b, p.a}) h = (h ^ std::bit_cast<std::uint32_t>(c)) * 1099511628211ull;
  return h;
}

LoadedStudy inMemory(const LoadedStudy& loaded) {
  LoadedStudy out = loaded;
  for (auto& s : out.sequences) {
    std::vector<Volume> frames;
    for (int f = 0; f < s.frameCount(); ++f) frames.push_back(s.frame(f));
    Sequence m = Sequence::fromFrames(s.name(), std::move(frames), s.timing());
    m.setValueRange(s.valueRange());
    s = m;
  }
  return out;
}

namespace {

// One animation as every method renders it in the bench: the scene, its view segments, the
// study's settings.
struct BenchScene {
  const Scene& data;
  const std::vector<ViewSegment>& segments;
  RenderSettings render;
  std::size_t pixels = 0;
  int frames = 0;
  double trl_s = 0;
};

// What every method is checked and accounted against: BF-SL1's frame hashes and, per frame >= 1,
// which of its pixels differ from the frame before (set by the first BF-SL1 run).
struct Reference {
  std::vector<std::uint64_t> hashes;
  std::vector<std::vector<std::uint8_t>> changed;
};

// One run of method m: its frame times, whether its frames are BF-SL1's, and its ray accounting
// over the frames after the first (the share recast, precision and recall against the pixels
// that changed in BF-SL1's frames).
MethodTiming runMethod(const BenchScene& b, Method m, Reference& ref) {
  RenderSettings rs = b.render;
  rs.method = m;
  MethodTiming run;
  run.method = m;
  run.preprocess_s = b.trl_s;
  // The cast mask is the bench's own accounting, not the method's: touched here, so that its first
  // touch (fresh pages) does not fall on the first frame's clock.
  std::vector<std::uint8_t> cast(b.pixels, 0);
  std::vector<std::uint64_t> hashes;
  const bool isReference = m == Method::BfSl1 && ref.changed.empty();
  Image previous;
  double castNext = 0, castChanged = 0, changedAll = 0;
  renderSegments(b.data, b.segments, rs, [&](int f, const Image& image, const FrameStats& stats) {
    run.frames.push_back(stats);
    hashes.push_back(imageHash(image));
    if (isReference) {
      std::vector<std::uint8_t> c(b.pixels, 0);
      if (f > 0)
        for (std::size_t p = 0; p < b.pixels; ++p) c[p] = image.pixels[p] == previous.pixels[p] ? 0 : 1;
      ref.changed.push_back(std::move(c));
      previous = image;
    }
    if (f == 0) return;
    const auto& c = ref.changed[std::size_t(f)];
    for (std::size_t p = 0; p < b.pixels; ++p) {
      castNext += cast[p];
      castChanged += cast[p] & c[p];
      changedAll += c[p];
    }
  }, run.preprocess_s, &cast);
  if (m == Method::BfSl1 && ref.hashes.empty()) ref.hashes = hashes;
  run.identical = hashes == ref.hashes;
  summarizeTiming(run);
  const double nextPixels = double(b.pixels) * double(std::max(b.frames - 1, 0));
  run.recastShare = nextPixels > 0 ? castNext / nextPixels : 0.0;
  run.precision = castNext > 0 ? castChanged / castNext : 1.0;
  run.recall = changedAll > 0 ? castChanged / changedAll : 1.0;
  return run;
}

// The oracle, a lower bound: BF-SL2's intervals, the first frame of every view segment in full,
// then exactly the rays whose BF-SL1 pixel changed; no pre-processing counted.
OracleTiming timeOracle(const BenchScene& b, const Reference& ref) {
  OracleTiming out;
  RenderSettings rs = b.render;
  rs.method = Method::BfSl2;
  double changedPixels = 0;
  std::unique_ptr<BruteForceRenderer> oracle;
  std::size_t segment = 0;
  for (int f = 0; f < b.frames; ++f) {
    if (!oracle || f > b.segments[segment].last) {
      if (oracle) ++segment;
      oracle = std::make_unique<BruteForceRenderer>(withTransferFunctions(b.data, b.segments[segment].tfs),
                                                    b.segments[segment].camera, rs);
      oracle->preprocess();
    }
    FrameStats st;
    const auto t = Clock::now();
    // A new view or transfer function changes every pixel: the segment's first frame is cast in full.
    const bool full = f == b.segments[segment].first;
    oracle->renderFrame(f, st, full ? nullptr : &ref.changed[std::size_t(f)]);
    const double s = secondsSince(t);
    if (f == 0) {
      out.firstFrame_s = s;
    } else {
      out.nextFrames_s += s;
      out.nextStep_s += st.stepSeconds;
    }
    if (f > 0)
      for (auto c : ref.changed[std::size_t(f)]) changedPixels += c;
  }
  out.total_s = out.firstFrame_s + out.nextFrames_s;
  if (b.frames > 1) {
    out.nextFrames_s /= double(b.frames - 1);
    out.nextStep_s /= double(b.frames - 1);
    out.changedShare = changedPixels / (double(b.pixels) * double(b.frames - 1));
  }
  return out;
}

}  // namespace

BenchResult runBench(const LoadedStudy& loaded, const BenchOptions& opt) {
  const Study& study = loaded.study;
  const LoadedStudy memory = inMemory(loaded);
  glm::dvec3 lo, hi;
  worldBounds(memory.sequences, lo, hi);
  const Camera camera = fitCamera(study.camera, lo, hi, study.width, study.height);

  BenchResult out;
  static_cast<BenchHead&>(out) = BenchHead::of(memory);
  const auto t0 = Clock::now();
  const Scene data = memory.makeScene();
  out.trl_s = secondsSince(t0);
  for (const auto& s : memory.sequences) out.voxelFrames += double(s.dims().count()) * s.frameCount();
  out.readBandwidth_GBps = measureReadBandwidth(study.render.threads);
  out.firstTouch = measureFirstTouch(study.render.threads);
  const std::vector<ViewSegment> segments = viewSegments(memory, camera, 0, out.frames - 1);
  const BenchScene b{data, segments, study.render, std::size_t(study.width) * std::size_t(study.height), out.frames,
                     out.trl_s};

  std::vector<Method> methods{Method::BfSl1};
  for (Method m : opt.methods)
    if (m != Method::BfSl1) methods.push_back(m);
  // Repeats run in rounds, every method once per round (BF-SL1 first), so that a slow or fast
  // spell of the machine falls on all methods alike; each method keeps its best round.
  Reference ref;
  std::vector<MethodTiming> best(methods.size());
  for (int rep = 0; rep < std::max(1, opt.repeat); ++rep)
    for (std::size_t mi = 0; mi < methods.size(); ++mi) {
      const MethodTiming run = runMethod(b, methods[mi], ref);
      const bool identical = run.identical && (rep == 0 || best[mi].identical);
      if (rep == 0 || run.total_s < best[mi].total_s) best[mi] = run;
      best[mi].identical = identical;
    }
  out.methods = best;
  out.oracle = timeOracle(b, ref);
  for (auto& m : out.methods) {
    m.gain = m.total_s / out.methods.front().total_s;
    m.vsOracle = out.oracle.total_s > 0 ? m.total_s / out.oracle.total_s : 0.0;
  }
  return out;
}

void summarizeTiming(MethodTiming& run) {
  run.firstFrame_s = run.frames.empty() ? 0.0 : run.frames.front().seconds;
  double next = 0, step = 0;
  for (std::size_t f = 1; f < run.frames.size(); ++f) {
    next += run.frames[f].seconds;
    step += run.frames[f].stepSeconds;
  }
  run.nextFrames_s = run.frames.size() > 1 ? next / double(run.frames.size() - 1) : 0.0;
  run.nextStep_s = run.frames.size() > 1 ? step / double(run.frames.size() - 1) : 0.0;
  run.total_s = run.preprocess_s + run.firstFrame_s + next;
}

nlohmann::json timingJson(const MethodTiming& m) {
  nlohmann::json r;
  r["method"] = toString(m.method);
  r["preprocess_s"] = m.preprocess_s;
  r["first_frame_s"] = m.firstFrame_s;
  r["next_frames_s"] = m.nextFrames_s;
  r["next_frames_step_s"] = m.nextStep_s;
  r["total_s"] = m.total_s;
  r["gain"] = m.gain;
  r["identical_to_bf_sl1"] = m.identical;
  for (const auto& f : m.frames) r["per_frame"].push_back(tvcast::toJson(f));
  return r;
}

double nsPerSampleThread(const MethodTiming& m, int threads) {
  double seconds = 0, samples = 0;
  for (const auto& f : m.frames) {
    seconds += f.seconds;
    samples += double(f.samples);
  }
  return samples > 0 ? seconds * double(std::max(1, threads)) / samples * 1e9 : 0.0;
}

BenchHead BenchHead::of(const LoadedStudy& loaded) {
  const Study& s = loaded.study;
  return {s.name, s.width, s.height, loaded.frames(), resolveThreads(s.render.threads)};
}

nlohmann::json BenchHead::toJson() const {
  return {{"study", study}, {"width", width}, {"height", height}, {"frames", frames}, {"threads", threads},
          {"machine", machineInfo()}};
}

nlohmann::json BenchResult::toJson() const {
  nlohmann::json j = BenchHead::toJson();
  j["trl_s"] = trl_s;
  j["trl_voxel_frames"] = voxelFrames;
  j["read_bandwidth_GBps"] = readBandwidth_GBps;
  j["first_touch_GBps"] = {{"small_pages", firstTouch.smallPages_GBps}, {"huge_pages", firstTouch.hugePages_GBps}};
  j["oracle"] = {{"first_frame_s", oracle.firstFrame_s}, {"next_frames_s", oracle.nextFrames_s},
                 {"next_frames_step_s", oracle.nextStep_s},
                 {"total_s", oracle.total_s}, {"changed_share", oracle.changedShare}};
  for (const auto& m : methods) {
    nlohmann::json r = timingJson(m);
    r["recast_share"] = m.recastShare;
    r["precision"] = m.precision;
    r["recall"] = m.recall;
    r["vs_oracle"] = m.vsOracle;
    const double ns = nsPerSampleThread(m, threads);
    r["ns_per_sample_thread"] = ns;
    r["samples_per_s_thread"] = ns > 0 ? 1e9 / ns : 0.0;
    j["methods"].push_back(r);
  }
  return j;
}

std::string BenchResult::table() const {
  std::ostringstream s;
  char line[256];
  std::snprintf(line, sizeof line,
                "%s: %dx%d, %d frames, %d threads, SIMD %s, TRL built in %.3f s (%.2f G voxel-frames/s; memory reads "
                "%.1f GB/s; first writes to fresh pages %.1f GB/s in 4 KiB pages, %.1f GB/s in 2 MiB pages)\n",
                study.c_str(), width, height, frames, threads, sampleKernelTarget(), trl_s,
                trl_s > 0 ? voxelFrames / trl_s * 1e-9 : 0.0, readBandwidth_GBps, firstTouch.smallPages_GBps,
                firstTouch.hugePages_GBps);
  s << line;
  s << "Method    PP (s)  First fr. (s)  next fr. (s)  step (s)  gain   skipped rays  samples      ns/sample  = BF-SL1  recast  "
       "precision  x oracle\n";
  for (const auto& m : methods) {
    double cast = 0, all = 0, samples = 0;
    for (const auto& f : m.frames) {
      cast += double(f.raysCast);
      all += double(f.raysCast + f.raysMissed + f.raysUnchanged);
      samples += double(f.samples);
    }
    std::snprintf(line, sizeof line,
                  "%-8s  %6.3f  %13.4f  %12.4f  %8.4f  %5.3f  %11.1f%%  %11.0f  %9.2f  %-6s  %5.1f%%  %8.1f%%  %8.2f\n",
                  toString(m.method).c_str(), m.preprocess_s, m.firstFrame_s, m.nextFrames_s, m.nextStep_s, m.gain,
                  all > 0 ? 100.0 * (1.0 - cast / all) : 0.0, samples, nsPerSampleThread(m, threads),
                  m.identical ? "yes" : "NO",
                  100.0 * m.recastShare, 100.0 * m.precision, m.vsOracle);
    s << line;
  }
  std::snprintf(line, sizeof line,
                "oracle    (exactly the changed rays, BF-SL2 intervals): first %.4f s, next %.4f s (step %.4f s), total "
                "%.3f s; %.1f%% of the pixels change per frame\n",
                oracle.firstFrame_s, oracle.nextFrames_s, oracle.nextStep_s, oracle.total_s, 100.0 * oracle.changedShare);
  s << line;
  return s.str();
}

double measureReadBandwidth(int threads) {
  constexpr std::size_t kBytes = std::size_t(256) << 20, kChunk = std::size_t(8) << 20;
  std::vector<std::uint64_t, LargeAllocator<std::uint64_t>> buffer(kBytes / 8, 1);
  const int chunks = int(kBytes / kChunk);
  std::vector<std::uint64_t> sums(std::size_t(chunks), 0);
  double best = 0;
  for (int round = 0; round < 3; ++round) {
    const auto t0 = Clock::now();
    forEachIndex(chunks, threads, [&](int c) {
      const std::uint64_t* p = buffer.data() + std::size_t(c) * (kChunk / 8);
      std::uint64_t sum = 0;
      for (std::size_t i = 0; i < kChunk / 8; ++i) sum += p[i];
      sums[std::size_t(c)] = sum;
    });
    const double s = secondsSince(t0);
    if (s > 0) best = std::max(best, double(kBytes) / s * 1e-9);
  }
  std::uint64_t total = 0;
  for (std::uint64_t x : sums) total += x;
  return total == kBytes / 8 ? best : 0.0;  // the sum keeps the reads from being optimized away
}

FirstTouch measureFirstTouch(int threads) {
  constexpr std::size_t kBytes = std::size_t(256) << 20, kChunk = std::size_t(8) << 20;
  auto rate = [&](int advice) {
    void* p = mmap(nullptr, kBytes, PROT_READ | PROT_WRITE, MAP_PRIVATE | MAP_ANONYMOUS, -1, 0);
    if (p == MAP_FAILED) return 0.0;
    madvise(p, kBytes, advice);
    const auto t0 = Clock::now();
    forEachIndex(int(kBytes / kChunk), threads,
                 [&](int c) { std::memset(static_cast<char*>(p) + std::size_t(c) * kChunk, 1, kChunk); });
    const double s = secondsSince(t0);
    munmap(p, kBytes);
    return s > 0 ? double(kBytes) / s * 1e-9 : 0.0;
  };
  FirstTouch out;
  out.smallPages_GBps = rate(MADV_NOHUGEPAGE);
  out.hugePages_GBps = rate(MADV_HUGEPAGE);
  return out;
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
  j["simd"] = sampleKernelTarget();
  const std::time_t now = std::time(nullptr);
  char date[32];
  std::strftime(date, sizeof date, "%Y-%m-%d", std::gmtime(&now));
  j["date"] = date;
  return j;
}

}  // namespace tvcast
