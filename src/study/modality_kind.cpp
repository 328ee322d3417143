#include "study/modality_kind.h"

namespace tvcast {

std::string toString(ModalityKind k) {
  switch (k) {
    case ModalityKind::MR: return "MR";
    case ModalityKind::CT: return "CT";
    case ModalityKind::SPECT: return "SPECT";
    case ModalityKind::PET: return "PET";
    case ModalityKind::fMRI: return "fMRI";
  }
  return "?";
}

std::optional<ModalityKind> parseModalityKind(const std::string& s) {
  for (auto k : {ModalityKind::MR, ModalityKind::CT, ModalityKind::SPECT, ModalityKind::PET, ModalityKind::fMRI})
    if (toString(k) == s) return k;
  return std::nullopt;
}

std::vector<std::string> modalityKindNames() { return {"MR", "CT", "SPECT", "PET", "fMRI"}; }

}  // namespace tvcast
