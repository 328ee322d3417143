#pragma once
#include <filesystem>
#include <functional>
#include <string>
#include <vector>

namespace tvcast {

// GDCM stops the whole process on some malformed files (an assert() in its parser, e.g. on a file
// of zero bytes followed by "DICM", or an RT Dose it misreads). tvcast reads no DICOM file in its
// own process before a child process (fork) has read it the same way and come back: per file, an
// empty string when `probe(file)` returned, else why not ("the DICOM parser aborted (signal 6)",
// or the exception's message). Each file's result comes from a child; after one aborts, a new
// child goes on with the next file. A child that makes no progress for `timeout_s` is stopped.
std::vector<std::string> probeInChildren(const std::vector<std::filesystem::path>& files,
                                         const std::function<void(const std::filesystem::path&)>& probe,
                                         double timeout_s = 120.0);

}  // namespace tvcast
