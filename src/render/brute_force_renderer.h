#pragma once
#include <memory>
#include <optional>
#include <vector>

#include "core/camera.h"
#include "core/image.h"
#include "core/sequence_reader.h"
#include "render/frame_bricks.h"
#include "render/render_settings.h"
#include "render/renderer.h"
#include "render/scene.h"
#include "render/scene_sampler.h"
#include "render/temporal_summary.h"
#include "render/trim_gate.h"
#include "render/view_rays.h"
#include "render/voxel_quads.h"

namespace tvcast {

// The paper's reference methods: every frame cast from scratch, every modality of the study
// sampled in its own index space over the ray's interval list.
// BF-SL1 samples each modality inside the temporal bounding box of its voxels non-empty at some
// frame; BF-SL2 adds a per-view pre-pass giving each modality the samples between its first and
// last sample in a cell that may contribute at some frame.
class BruteForceRenderer : public Renderer {
 public:
  BruteForceRenderer(const Scene& scene, const Camera& camera, const RenderSettings& settings);

  void preprocess() override;
  void render(int first, int last, const FrameSink& sink) override;
  // 0 <= frame < the scene's frames; preprocess() first. With `only` (a byte per pixel), only the
  // pixels set there are cast; the others stay transparent (the benchmark's oracle). One frame at
  // a time: the frames' voxels are read into buffers the renderer keeps, and the frame is drawn
  // into an image it keeps (valid until the next call).
  const Image& renderFrame(int frame, FrameStats& stats, const std::vector<std::uint8_t>* only = nullptr) const;
  // A new view of the same modalities: the rays, the shaders and BF-SL2's per-view ranges are
  // made again; the temporal summary, which no view changes, is kept (preprocess() once).
  void setCamera(const Camera& camera);
  // With `on`, each frame's samples are taken only in the bricks active at that frame
  // (FrameBricks): the same frames, fewer samples. View segments of one frame are cast so. Rays are
  // trimmed to those bricks where their tile's trims pay (TrimGate), or with `everyRay` all of them
  // (the same frames; the tests check each trim so).
  void leapFrameBricks(bool on, bool everyRay = false) {
    leapFrameBricks_ = on;
    trimEveryRay_ = everyRay;
  }

 private:
  struct Modality {
    Sequence sequence;  // decoded frames
    TransferFunction tf;
    std::shared_ptr<const CellGrid> region;
    std::shared_ptr<const SampleRegion> sampleRegion;
    Classifier classifier;
    ViewRays view;
    TemporalSummary summary;
    std::shared_ptr<const SampleShader> shader;  // nullptr: unshaded
    ModalityData data;  // the source, for a new view's shader
  };
  // One frame's cast as its tiles share it: the scene, the image, the ranges' sources.
  struct FrameCast {
    SceneSampler scene;
    Image& image;
    const std::vector<std::uint8_t>* only;  // nullptr: every pixel
    std::optional<Box> boxes[kMaxModalities];  // per modality SL1's box (sl1Boxes)
    ViewRays::PixelRect reach;
    ViewRays::PixelRect drawn;  // the image's pixels outside it are transparent already
    bool sl2 = false, reuse = false, keep = false;  // BF-SL2's ranges; SL1's kept ones read, or kept
  };
  void prepareSl2();
  // The frame's voxels read by readers_ (with their quads and frame bricks); the scene over them.
  void readFrame(int frame) const;
  SceneSampler frameScene() const;
  // The pixels x0 <= x < x1, y0 <= y < y1 of c.image.
  void castTile(const FrameCast& c, int x0, int y0, int x1, int y1, FrameStats& ts) const;
  void forgetSl1Ranges();
  void buildFrameBricks(int frame) const;  // frameBricks_ for the frame readers_ hold
  // Per modality SL1's box (leaping frame bricks, only its part where some brick is active) into
  // boxes[0 .. modalities); the pixels outside the rectangle returned miss every one.
  ViewRays::PixelRect sl1Boxes(std::optional<Box>* boxes) const;
  RenderSettings settings_;
  FusionMode fusion_;
  int frames_;
  std::vector<Modality> modalities_;
  // Per modality, the reader of its frames, holding the frame being rendered (static: frame 0); a
  // TRL's decoded frames step from the one before.
  mutable std::vector<SequenceReader> readers_;
  // Per modality, the VoxelQuads of its reader's frame where they suit (quadsFor_: the frame they are of, -1 none).
  mutable std::vector<VoxelQuads> quads_;
  mutable std::vector<int> quadsFor_;
  bool leapFrameBricks_ = false, trimEveryRay_ = false;
  mutable std::vector<std::optional<FrameBricks>> frameBricks_;  // per modality, those of bricksFrame_
  mutable std::vector<int> bricksFrame_;                          // -1: none built
  // BF-SL2: pixel (x, y), modality m at q * modalities + m, q = TileOrder(image, tileSize).at(x, y).
  LargeVector<SampleRange> sl2Ranges_;
  // BF-SL1 without frame bricks: the SL1 ranges of the view (same index), kept from its first
  // whole frame (sl1Kept_) for the next ones; a new view or summary clears them.
  mutable LargeVector<SampleRange> sl1Ranges_;  // on huge pages (reserveOnHugePages), 5 MB at 800x800
  mutable LargeVector<double> sl1Scales_;  // per pixel (at q), its ViewRays::stepScale (kept with the ranges)
  mutable bool sl1Kept_ = false;
  // The frame drawn last: every pixel a frame does not cast is made transparent, except those
  // outside image_'s rectangle drawn_, which are already (a new image per frame, 10 MB at 800x800,
  // was zeroed and faulted in again at every frame).
  mutable Image image_;
  mutable ViewRays::PixelRect drawn_;
  bool prepared_ = false;
};

}  // namespace tvcast
