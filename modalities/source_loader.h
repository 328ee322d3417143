#pragma once
#include "sequence.h"
#include "study.h"

namespace tvcast {

// The modality's frames from its study source: {"phantom": "fireball" | "movingball",
// "size": N, "frames": F}. Errors name the study file and the source's JSON path.
Sequence loadSource(const Study& study, const ModalitySpec& modality);

}  // namespace tvcast
