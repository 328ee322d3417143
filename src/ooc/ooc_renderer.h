#pragma once
#include <cstdint>
#include <functional>
#include <memory>
#include <optional>
#include <vector>

#include "classify/classifier.h"
#include "core/camera.h"
#include "core/image.h"
#include "core/large_allocator.h"
#include "ooc/block_cache.h"
#include "ooc/block_store.h"
#include "ooc/unit_walk.h"
#include "render/fusion.h"
#include "render/render_settings.h"
#include "render/renderer.h"
#include "render/view_rays.h"

namespace tvcast {

// Out-of-core rendering (the paper's section 6; docs/out-of-core.md) from a BlockStore under a memory budget.
//
// Each modality's blocks are visited front to back (its octree's children ordered by the side of
// their split planes the rays start on); with several modalities a unit is one block of each
// modality (or "before"/"after" its samples), visited in the nested order, which is front to back
// along every ray because each modality's octree is a BSP of its own index space. A unit renders
// its sub-image: every due ray continues over its samples whose cells lie in the unit's blocks,
// from the colour accumulated in front of it, so the frame is the in-core frame bit for bit (the
// same samples, composited in the same order). A unit is skipped when every due ray of its
// footprint is opaque, or when none of its pixels is due.
//
// Methods: bf-sl1 (every ray at every frame), coh-sl1 and coh-sl3 (only the due rays of the
// T-Buffer, SL3 refining each modality's range; at a span's first frame that follows the previous
// span's last, a ray keeps its colour unless a sample it composited there changes, which the
// blocks' bases mark, and is otherwise only walked for its next prediction), simul (per span, every frame of the span rendered
// through each unit's blocks before the next unit; a ray's run through a unit is recast only when
// the colour in front of it or one of its samples changed). A time-varying block is read from its
// frame files (FrameBlock): its base while it is not resident, and at each frame only that
// frame's slice (the changing voxels' values and the cells' next changes), so Simul reads each of
// a span's files once. Only when the transfer function's empty threshold or selection differ from
// the store's (whose cell activity is then not exact for it) are the span's whole block files read,
// with the activity built as they are. BF-SL2 and Coh-SL2 need a per-view pass over the whole grid
// and are not available out of core, as in the paper.
class OutOfCoreRenderer : public Renderer {
 public:
  // tfs: per stored modality; memoryBudget: bytes for the image, the T-Buffer and resident
  // blocks (0: unlimited); with `countProcess`, also for what the process holds already (its
  // resident set when the renderer is made, freed heap returned first). Throws
  // std::invalid_argument when the budget cannot hold that, the image and its per-pixel state.
  // `gradients`: per static modality whose transfer function shades (or has a gradient opacity),
  // its normals (GradientVolume::of its frame, as in core), held beside the blocks. A shaded
  // time-varying modality is lit from its blocks' voxels, as in core from the frame's: its store
  // must have been built shaded (StoredModality::halo), else std::invalid_argument naming it.
  // `regions`: per modality the study's region in its index space (Region::inIndexSpace), for
  // exactly the modalities the store's blocks are clipped for.
  OutOfCoreRenderer(std::shared_ptr<const BlockStore> store, const std::vector<TransferFunction>& tfs,
                    FusionMode fusion, const Camera& camera, const RenderSettings& settings,
                    std::size_t memoryBudget, bool countProcess = false,
                    const std::vector<std::shared_ptr<const GradientVolume>>& gradients = {},
                    const std::vector<std::shared_ptr<const SampleRegion>>& regions = {});
  void preprocess() override;
  void render(int first, int last, const FrameSink& sink) override;

  static bool supports(Method m) {
    return m == Method::BfSl1 || m == Method::CohSl1 || m == Method::CohSl3 || m == Method::Simul;
  }
  int frames() const { return frames_; }
  std::size_t peakResidentBytes() const { return cache_.peakBytes(); }
  // Bytes of the image and per-pixel state the budget must hold besides the blocks.
  std::size_t fixedBytes() const { return fixedBytes_; }

  using Unit = BlockUnit;
  static constexpr int kBefore = kBeforeBlock, kAfter = kAfterBlock;

 private:
  struct Span {
    int first = 0, frames = 1;
    std::vector<Unit> units;                             // front to back
    std::optional<Box> sampleBox[kMaxModalities];        // SL1, index space
    int modalitySpan[kMaxModalities] = {};
  };
  int spanOf(int frame) const;
  // Pixel (x, y)'s ray into r.modality[0 .. modalities) (the others are not touched): a tile keeps
  // one SceneRay for its pixels.
  void setRay(int x, int y, SceneRay& r) const;
  // Per pixel, its SL1 ranges in span `sp` (ranges[p * modalities + m]); fn(p, ranges) after each.
  void sl1Ranges(const Span& sp, LargeVector<SampleRange>& ranges,
                 const std::function<void(std::size_t, const SampleRange*)>& fn);

  // The frame blocks (of the modalities read from frame files) of the span's units that
  // `wanted(u)`, moved to span frame lt together (BlockCache::prepareFrames): the units' loads
  // then find them there. Returns per unit of sp.units whether it was wanted (1).
  std::vector<std::uint8_t> prepareUnits(const Span& sp, int lt, const std::function<bool(const Unit&)>& wanted);

  // The frame-to-frame methods (bf-sl1, coh-sl1, coh-sl3; ooc_frame_to_frame.cpp).
  struct FrameRays;
  void renderFrames(int first, int last, const FrameSink& sink);
  void startSpan(int t, const Span& sp, FrameRays& rays);
  void probeSpanStart(const Span& sp, FrameRays& rays);
  void selectDueRays(int t, const Span& sp, FrameRays& rays, Image& image, FrameStats& stats);
  void walkDueRays(const Span& sp, int lt, FrameRays& rays, FrameStats& stats);
  void finishDueRays(int t, const Span& sp, FrameRays& rays, Image& image, FrameStats& stats);

  // Simul: per span, every frame through one unit before the next (ooc_simul.cpp).
  struct SimulRays;
  void renderSimul(int first, int last, const FrameSink& sink);
  // Modality m's shader when its transfer function shades; returns the bytes it holds.
  std::size_t setUpShading(std::size_t m, const TransferFunction& tf, const std::shared_ptr<const GradientVolume>& gradients);
  void simulUnit(const Unit& u, const Span& sp, int t0, int t1, const std::vector<std::vector<int>>& uses,
                 std::vector<std::vector<int>>& unitsLeft, SimulRays& rays, FrameStats& spanStats);
  // Whether the unit's frames t0..t1 are rendered together (simulUnitFrames), else one frame at a
  // time (simulUnitFrame; with per-frame copies of the blocks flagged in `copies`).
  bool simulTogether(const Unit& u, const Span& sp, int t0, int t1, const std::vector<std::vector<int>>& uses,
                     bool* copies) const;
  void simulUnitFrame(const UnitBlocks& ub, int lt, int L, SimulRays& rays);
  void simulUnitFrames(const std::vector<UnitBlocks>& ubs, int t0, int t1, int L, SimulRays& rays);
  // One ray's run through the unit at span frame lt; `ray` is set on first use (raySet). Returns the
  // samples taken.
  int simulStep(const UnitBlocks& ub, std::size_t p, int lt, int L, SimulRays& rays,
                SceneRay& ray, bool& raySet) const;
  void emitSimulFrames(const Span& sp, int t0, int t1, const SimulRays& rays, const FrameStats& spanStats,
                       double spanSeconds, std::int64_t reads0, std::int64_t bytes0, const FrameSink& sink);

  std::shared_ptr<const BlockStore> store_;
  FusionMode fusion_;
  RenderSettings settings_;
  Camera camera_;
  std::vector<Classifier> classifiers_;
  std::unique_ptr<SampleShader> shaders_[kMaxModalities];  // nullptr: unshaded
  std::shared_ptr<const SampleRegion> regions_[kMaxModalities];  // nullptr: not clipped
  std::vector<ViewRays> views_;
  std::vector<double> stepScales_;  // per pixel (y * width + x), ViewRays::stepScale of the camera
  std::vector<Span> spans_;
  bool fromSlices_[kMaxModalities] = {};  // frame-to-frame methods read the modality's frame files
  int frames_ = 1;
  std::size_t fixedBytes_ = 0, processBytes_ = 0;
  BlockCache cache_;
  bool prepared_ = false;
};

}  // namespace tvcast
