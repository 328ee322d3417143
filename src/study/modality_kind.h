#pragma once
#include <optional>
#include <string>
#include <vector>

namespace tvcast {

enum class ModalityKind { MR, CT, SPECT, PET, fMRI };
std::string toString(ModalityKind k);
std::optional<ModalityKind> parseModalityKind(const std::string& s);
std::vector<std::string> modalityKindNames();

}  // namespace tvcast
