#include "modality_presets.h"

namespace tvcast {

TransferFunction presetTransferFunction(ModalityKind kind, ValueRange range) {
  const double lo = range.lo, span = range.hi > range.lo ? range.hi - range.lo : 1.0;
  auto at = [&](double f) { return lo + f * span; };
  TransferFunction tf;
  tf.colormapRange = {range.lo, range.lo + span};
  switch (kind) {
    case ModalityKind::MR:
      tf.colormap = "grey";
      tf.emptyThreshold = at(0.08);
      tf.opacity = {{at(0.08), 0.0}, {at(0.25), 0.1}, {at(0.55), 0.3}, {at(1.0), 0.4}};
      tf.shading = TransferFunction::Shading{};  // anatomy reads as a lit surface
      break;
    case ModalityKind::CT:
      tf.colormap = "bone";
      tf.emptyThreshold = at(0.3);
      tf.opacity = {{at(0.3), 0.0}, {at(0.6), 0.2}, {at(1.0), 0.6}};
      tf.shading = TransferFunction::Shading{};
      break;
    case ModalityKind::SPECT:
      tf.colormap = "hot";
      tf.emptyThreshold = at(0.1);
      tf.opacity = {{at(0.1), 0.0}, {at(1.0), 0.5}};
      break;
    case ModalityKind::PET:
      tf.colormap = "rainbow";
      tf.emptyThreshold = at(0.1);
      tf.opacity = {{at(0.1), 0.0}, {at(1.0), 0.5}};
      break;
    case ModalityKind::fMRI:
      tf.colormap = "hot";
      tf.emptyThreshold = at(0.15);
      tf.opacity = {{at(0.15), 0.0}, {at(1.0), 0.3}};
      break;
  }
  return tf;
}

}  // namespace tvcast
