#pragma once
#include <filesystem>
#include <memory>
#include <vector>

#include "study/study.h"

namespace tvcast {

// Encodes RGB8 frames (toRgb8's layout) into an MP4 (H.264, libx264) or a WebM (VP9, libvpx)
// through FFmpeg's libraries. Timestamps in milliseconds: at a constant rate each frame lasts
// 1/fps s; with time_true, durations_s[f] scaled so that they sum to the video's length. yuv420p
// needs even sides: an odd last column or row is repeated (the decoded video is one pixel wider
// or taller). The file is complete once finish() returns; a writer dropped before leaves a
// partial file (written inside the output stage, so never seen).
class VideoWriter {
 public:
  // Throws std::runtime_error naming `path` when the encoder is missing or cannot be opened.
  VideoWriter(const std::filesystem::path& path, const VideoSpec& spec, int width, int height);
  ~VideoWriter();
  VideoWriter(const VideoWriter&) = delete;
  VideoWriter& operator=(const VideoWriter&) = delete;

  // One frame shown for duration_ms milliseconds (>= 1).
  void add(const std::vector<unsigned char>& rgb, long long duration_ms);
  void finish();

  // Why FFmpeg cannot write `spec` (its encoder missing), empty when it can: checked before rendering.
  static std::string problem(const VideoSpec& spec);
  // Per frame, milliseconds: 1000 / fps each, or with time_true the real durations scaled to the
  // length (length_s, else frames / fps), each at least 1 ms.
  static std::vector<long long> frameDurations_ms(const VideoSpec& spec, const std::vector<double>& durations_s);

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace tvcast
