#pragma once
#include "classify/transfer_function.h"
#include "study/modality_kind.h"

namespace tvcast {

// The default transfer function and colormap of a modality kind over its value range
// (all frames): MR grey, CT bone, SPECT hot, PET rainbow, fMRI hot.
TransferFunction presetTransferFunction(ModalityKind kind, ValueRange range);

}  // namespace tvcast
