#pragma once
#include <filesystem>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "core/image.h"
#include "core/sequence.h"
#include "render/frame_stats.h"
#include "render/render_settings.h"
#include "study/loaded_study.h"
#include "study/study.h"

namespace tvcast {

struct MethodTiming {
  Method method = Method::BfSl1;
  double preprocess_s = 0;   // the TRL build plus the method's own pre-processing
  double firstFrame_s = 0;
  double nextFrames_s = 0;   // mean over the frames after the first
  double nextStep_s = 0;     // of nextFrames_s: the data's step to the frame (FrameStats::stepSeconds)
  double total_s = 0;
  double gain = 0;           // total relative to BF-SL1's total
  bool identical = false;    // every frame equals BF-SL1's, bit for bit
  // Ray accounting over the frames after the first: rays cast, and of those the share whose pixel
  // changed from the frame before (BF-SL1's frames): the prediction's precision; and the share of
  // changed pixels that were cast (1 for an exact method).
  double recastShare = 0, precision = 0, recall = 0;
  double vsOracle = 0;       // total relative to the oracle's
  std::vector<FrameStats> frames;
};

// Sets a run's first-frame, mean next-frame and total times from its frames and preprocess_s.
void summarizeTiming(MethodTiming& run);
// The kernel's speed: the frames' seconds (pre-processing left out) times `threads`, over the
// samples they took, in nanoseconds per sample per thread (0 when no sample was taken).
double nsPerSampleThread(const MethodTiming& m, int threads);
// A method's timing record in the benches' JSON (per-frame stats included).
nlohmann::json timingJson(const MethodTiming& m);

struct BenchOptions {
  std::vector<Method> methods;  // BF-SL1 is always run first, as the reference
  int repeat = 1;               // each method runs this many times; the fastest run counts
};

// The lower bound: the first frame cast in full, then at each frame exactly the rays whose
// BF-SL1 pixel changed, each over its BF-SL2 interval (no pre-processing counted).
struct OracleTiming {
  double firstFrame_s = 0, nextFrames_s = 0, total_s = 0;
  double nextStep_s = 0;    // of nextFrames_s: decoding the frame
  double changedShare = 0;  // changed pixels over all pixels, frames after the first
};

// What every bench record starts with: the study, image size, frames and threads.
struct BenchHead {
  std::string study;
  int width = 0, height = 0, frames = 0, threads = 0;
  static BenchHead of(const LoadedStudy& study);
  // With the machine.
  nlohmann::json toJson() const;
};

// First writes to fresh memory in GB/s on `threads` threads (0: all cores): a new 256 MiB mapping
// written once in 4 KiB pages, another in 2 MiB pages (transparent huge pages, as LargeAllocator
// asks for). What the first fill of a new array costs beyond the writes (page faults, the
// kernel's zeroing, a virtual machine's backing of the pages); 0 where a mapping fails.
struct FirstTouch {
  double smallPages_GBps = 0, hugePages_GBps = 0;
};
FirstTouch measureFirstTouch(int threads);

struct BenchResult : BenchHead {
  double trl_s = 0;
  double voxelFrames = 0;       // the TRLs' voxels times their frames, encoded in trl_s
  double readBandwidth_GBps = 0;  // the machine's memory read bandwidth on the bench's threads, measured
  FirstTouch firstTouch;          // and its first writes to fresh memory
  OracleTiming oracle;
  std::vector<MethodTiming> methods;
  nlohmann::json toJson() const;
  // The paper's Table 2, with ray accounting.
  std::string table() const;
};

// Runs every method in this process on the same decoded data (sources are read into memory first,
// so reading them is not timed); each frame is checked against BF-SL1's.
BenchResult runBench(const LoadedStudy& study, const BenchOptions& options);

// Memory read bandwidth in GB/s on `threads` threads (0: all cores): the best of three parallel
// reads of a 256 MiB buffer (beyond any cache), the limit of a pass that streams frames (the TRL build).
double measureReadBandwidth(int threads);

// The study with every modality's frames read into memory (so reading is not timed).
LoadedStudy inMemory(const LoadedStudy& study);
// A hash of an image's bits: equal images, equal hashes.
std::uint64_t imageHash(const Image& image);

// Machine description for benchmark records: CPU model, cores, date.
nlohmann::json machineInfo();

}  // namespace tvcast
