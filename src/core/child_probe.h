#pragma once
#include <filesystem>
#include <functional>
#include <string>
#include <vector>

namespace tvcast {

// Third-party parsers can stop the whole process on malformed files: GDCM's assert() (a file of
// zero bytes followed by "DICM", an RT Dose it misreads), ITK's transform reader reading past a
// short parameter list. tvcast reads no such file in its own process before a child process
// (fork) has read it the same way and come back: per file, an empty string when `probe(file)`
// returned, else why not ("<parser> aborted (signal 6): ...", or the exception's message). After
// a child dies, a new one goes on with the next file. A file may take `cpu_s` seconds of
// processor time (a parser looping on a malformed field is stopped, SIGXCPU); a child that makes
// no progress for `timeout_s` is stopped. `parser` names the parser in the messages.
std::vector<std::string> probeInChildren(const std::vector<std::filesystem::path>& files,
                                         const std::function<void(const std::filesystem::path&)>& probe,
                                         const std::string& parser, double timeout_s = 120.0, double cpu_s = 20.0);

}  // namespace tvcast
