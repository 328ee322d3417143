#pragma once
#include <filesystem>
#include <memory>
#include <nlohmann/json.hpp>
#include <optional>
#include <vector>

#include "core/image.h"
#include "output/output_stage.h"
#include "output/video_writer.h"
#include "render/frame_stats.h"
#include "study/loaded_study.h"

namespace tvcast {

struct AnimationOptions {
  std::filesystem::path outDir;
  int firstFrame = 0, lastFrame = -1;   // inclusive; lastFrame -1: the last frame
  bool floatFrames = false;
  std::optional<std::filesystem::path> statsFile;
  bool progress = false;                // a progress bar on stderr
  // Out of core (a block store under this many bytes; --memory-budget): also when the study has
  // an out_of_core section. 0: as the study says.
  std::size_t memoryBudget = 0;
};

struct AnimationResult {
  double trlSeconds = 0.0;         // building the TRL (part of the pre-processing)
  double preprocessSeconds = 0.0;  // the TRL and the method's own pre-processing
  bool outOfCore = false;
  double storeSeconds = 0.0;       // opening or building the block store (out of core)
  std::size_t peakResidentBytes = 0;  // resident blocks at most (out of core)
  std::vector<FrameStats> frames;
};

// Frame f as its PNG shows it: RGB8 (toRgb8's layout) over the study's background, annotated (name,
// time, colour bars) when the study's output says so.
std::vector<unsigned char> frameRgb8(const LoadedStudy& study, int f, const Image& image);

// What a render writes: DIR/frame_NNNN.png per frame (and .exr with floatFrames), animation.gif,
// the video and index.html as the study's output asks, and the stats file; all inside a staging
// folder, moved into place by finish() (output_stage.h), so a run that fails leaves none of them.
class AnimationWriter {
 public:
  // The owner (no foreignStage) stages in options.outDir, locking it. With foreignStage, this
  // process writes its frames' files into the stage another process owns (an MPI rank's frames)
  // and nothing else. Throws before any frame for a video FFmpeg cannot write.
  AnimationWriter(const LoadedStudy& study, const AnimationOptions& options,
                  const std::optional<std::filesystem::path>& foreignStage = std::nullopt);
  ~AnimationWriter();
  AnimationWriter(const AnimationWriter&) = delete;
  AnimationWriter& operator=(const AnimationWriter&) = delete;

  std::filesystem::path stageDir() const;
  // Frame f's files; the owner keeps it for the GIF and the video (frames in order).
  void frame(int f, const Image& image);
  // Frame f's files only (an owner whose finish() reads every frame back from the stage).
  std::vector<unsigned char> writeFiles(int f, const Image& image);
  // The owner: the GIF, the video, the viewer page and the stats, then the commit. framesOnDisk:
  // the frames were written into the stage by other processes, and are read back from their PNGs.
  // ranks: per-rank records for the stats (tvcast-mpi).
  void finish(const AnimationResult& result, bool framesOnDisk = false, const nlohmann::json& ranks = nullptr);

 private:
  void keep(int f, std::vector<unsigned char> rgb);
  const LoadedStudy& study_;
  AnimationOptions options_;
  int last_ = 0;
  std::unique_ptr<OutputStage> stage_;         // the owner's
  std::optional<std::filesystem::path> foreign_;
  std::unique_ptr<VideoWriter> video_;
  std::vector<long long> video_ms_;
  std::string videoName_;
  std::vector<std::vector<unsigned char>> gifFrames_;
};

}  // namespace tvcast
