#pragma once
#include <filesystem>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "frame_stats.h"
#include "render_settings.h"
#include "sequence.h"
#include "loaded_study.h"
#include "study.h"

namespace tvcast {

struct MethodTiming {
  Method method;
  double preprocess_s = 0;   // the TRL build plus the method's own pre-processing
  double firstFrame_s = 0;
  double nextFrames_s = 0;   // mean over the frames after the first
  double total_s = 0;
  double gain = 0;           // total relative to BF-SL1's total
  bool identical = false;    // every frame equals BF-SL1's, bit for bit
  std::vector<FrameStats> frames;
};

struct BenchOptions {
  std::vector<Method> methods;  // BF-SL1 is always run first, as the reference
  int repeat = 1;               // each method runs this many times; the fastest run counts
};

struct BenchResult {
  std::string study;
  int width = 0, height = 0, frames = 0, threads = 0;
  double trl_s = 0;
  std::vector<MethodTiming> methods;
  nlohmann::json toJson() const;
  // The paper's Table 2, with ray accounting.
  std::string table() const;
};

// Runs every method in this process on the same decoded data (sources are read into memory first,
// so reading them is not timed); each frame is checked against BF-SL1's.
BenchResult runBench(const LoadedStudy& study, const BenchOptions& options);

// Machine description for benchmark records: CPU model, cores, date.
nlohmann::json machineInfo();

}  // namespace tvcast
