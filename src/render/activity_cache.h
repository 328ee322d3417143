#pragma once
#include <memory>
#include <vector>

#include "classify/transfer_function.h"
#include "render/brick_grid.h"
#include "trl/cell_activity.h"

namespace tvcast {

// The TRL methods' view-independent pre-processing of one modality for one classification: its
// cell activity and (Coh-SL3, Simul) brick grid. Kept across the view segments of an animation
// (output/view_segments.h), so a run that comes back to a transfer function, or a new view of the
// same one, does not build them again. The scene, and so each modality's TRL, region and grid,
// is the same for every segment; the classification is the transfer function (and the study's
// step, the same throughout).
class ActivityCache {
 public:
  struct Entry {
    std::shared_ptr<CellActivity> activity;
    std::shared_ptr<BrickGrid> bricks;  // nullptr until a method asks for it
  };
  // The entry of modality m under tf with the given stencil (CellActivity::build); a new, empty
  // one (activity nullptr) for the caller to fill when there is none yet.
  Entry& at(int modality, const TransferFunction& tf, int stencil);
  int builds() const { return builds_; }  // entries made

 private:
  struct Keyed {
    int modality, stencil;
    TransferFunction tf;
    Entry entry;
  };
  std::vector<std::unique_ptr<Keyed>> entries_;  // a few: one per modality and transfer function
  int builds_ = 0;
};

}  // namespace tvcast
