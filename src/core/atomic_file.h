#pragma once
#include <filesystem>
#include <string>

namespace tvcast {

// Throws std::runtime_error naming `file` and `what` when it cannot be an output file: a folder,
// or in a folder that does not exist. For checks before long work.
void checkOutputFile(const std::filesystem::path& file, const std::string& what);

// Writes `text` to `file` whole or not at all: into "<file>.partial", then renamed over it. On any
// failure the partial file is removed and std::runtime_error names the file and `what`.
void writeFileAtomically(const std::filesystem::path& file, const std::string& text, const std::string& what);

}  // namespace tvcast
