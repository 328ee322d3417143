#pragma once
#include <filesystem>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <vector>

#include "classify/transfer_function.h"
#include "core/camera.h"
#include "render/fusion.h"
#include "render/render_settings.h"
#include "study/modality_kind.h"
#include "study/region_spec.h"

namespace tvcast {

// A transfer function as the study gives it: fields left out take the modality preset's values.
struct TransferFunctionSpec {
  std::optional<std::vector<TransferFunction::OpacityPoint>> opacity;
  std::optional<std::vector<TransferFunction::ColorPoint>> colors;
  std::optional<std::string> colormap;
  std::optional<ValueRange> colormapRange;
  std::optional<double> emptyThreshold;
  std::optional<std::vector<ValueRange>> selection;
  std::optional<double> opacityUnit_mm;
  std::optional<std::optional<TransferFunction::Shading>> shading;  // given: on (with its settings) or off
  std::optional<std::vector<TransferFunction::OpacityPoint>> gradientOpacity;

  TransferFunction over(TransferFunction preset) const;
};

// A registration transform of a modality, in ITK's convention: it maps points of the study's world
// (the fixed image's physical space) to the modality's physical space, as `tvcast register` writes
// it; `invert` when the given transform maps the modality into the world instead.
struct TransformSpec {
  std::optional<std::filesystem::path> file;  // ITK transform file (.tfm, .txt, .h5, .mat), resolved
  std::optional<glm::dmat4> matrix;           // a 4x4 matrix, rows as given
  bool invert = false;
  std::string path;                           // JSON path, for errors
};

struct ModalitySpec {
  std::string name;
  std::optional<TransformSpec> transform;
  ModalityKind kind = ModalityKind::MR;
  nlohmann::json source;    // interpreted by modalities/ (phantoms, files)
  std::string sourcePath;   // JSON path of `source`, for errors
  TransferFunctionSpec transferFunction;
  // From frame `frame` on, `spec` over the transfer function in effect before; ascending frames.
  struct TransferFunctionChange {
    int frame = 0;
    TransferFunctionSpec spec;
  };
  std::vector<TransferFunctionChange> transferFunctionChanges;
};

// The camera as the study gives it; left-out parts are fitted to the modalities' world box.
struct CameraSpec {
  Projection projection = Projection::Perspective;
  std::optional<glm::dvec3> eye, center, up;
  std::string view = "anterior";  // used when eye is not given
  std::optional<double> distance_mm;
  double fovY_deg = 30.0;
  std::optional<double> orthoHeight_mm;
  double orbitDegPerFrame = 0.0;  // the eye turns about `up` through the centre, degrees per frame
  std::string where = "/camera";   // "<study file>: /camera", for errors found when the camera is fitted
};

// An MP4 (H.264) or WebM (VP9) of the frames, through FFmpeg's libraries.
struct VideoSpec {
  std::string container = "mp4";  // "mp4" (H.264) or "webm" (VP9)
  int fps = 5;                     // frames per second (time_true: the mean rate)
  bool timeTrue = false;           // each frame shown for a time proportional to its real duration
  double length_s = 0.0;           // time_true: the video's length in seconds (0: frames / fps)
  bool chroma444 = false;          // yuv444p (colour fidelity) instead of yuv420p
  std::optional<int> crf;          // constant rate factor (lower is better): H.264 0..51 (18), VP9 0..63 (24)
};

struct OutputSpec {
  std::optional<std::filesystem::path> dir;  // resolved against the study file
  bool gif = true;
  int gifFps = 5;
  bool floatFrames = false;
  glm::dvec3 background{0.0};
  bool annotations = true;  // the study's name, the frame's time and colour bars on PNG and GIF frames
  std::optional<VideoSpec> video;  // absent: no video
  bool viewer = false;             // index.html beside the frames: a page that plays them
};

// Out-of-core rendering (a block store under a memory budget), as the study gives it.
struct OutOfCoreSpec {
  std::optional<std::filesystem::path> store;  // the store's folder, resolved; default: <output>/store
  int spanFrames = 0;                          // frames per time span; 0: one span
  std::size_t memoryBudget = 0;                // bytes; 0: no budget (blocks stay resident)
  std::optional<std::size_t> blockBytes;       // octree split criterion; default from the budget
};

struct Study {
  std::filesystem::path file;     // the study file as given
  std::filesystem::path baseDir;  // relative paths resolve against it
  std::string name;
  std::vector<ModalitySpec> modalities;
  FusionMode fusion = FusionMode::Overlay;
  std::vector<RegionUse> regions;
  CameraSpec camera;
  RenderSettings render;
  int width = 800, height = 800;
  OutputSpec output;
  std::optional<OutOfCoreSpec> outOfCore;  // absent: rendered in core

  // Throws InputError naming the file and the JSON path.
  static Study load(const std::filesystem::path& file);
  static Study parse(const nlohmann::json& j, const std::filesystem::path& file);
  std::filesystem::path resolve(const std::filesystem::path& p) const;
};

// Image and memory limits that refuse absurd requests before allocating.
inline constexpr int kMaxImageSide = 16384;

// The camera of the study for a world-space box [lo, hi] of the modalities (mm).
Camera fitCamera(const CameraSpec& spec, const glm::dvec3& worldLo, const glm::dvec3& worldHi, int width, int height);

}  // namespace tvcast
