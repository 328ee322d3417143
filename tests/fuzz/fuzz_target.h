#pragma once
// What every harness shares (docs/fuzzing.md): the libFuzzer entry point, and the rule for what may
// leave a harness. tvcast's promise for bad input is a clear error naming the file, so a harness
// lets through only exceptions whose message starts with the name it gave the input; anything
// else (another exception, a crash, a sanitizer report, an allocation beyond libFuzzer's limit)
// is a finding.
#include <unistd.h>

#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <exception>
#include <filesystem>
#include <fstream>
#include <string>

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size);

namespace tvcast::fuzz {

// The input written to a file of this process's own (ITK and GDCM read files, not buffers).
inline std::filesystem::path inputFile(const std::uint8_t* data, std::size_t size, const std::string& extension) {
  const std::filesystem::path p =
      std::filesystem::temp_directory_path() / ("tvcast-fuzz-" + std::to_string(::getpid()) + extension);
  std::ofstream(p, std::ios::binary | std::ios::trunc).write(reinterpret_cast<const char*>(data), std::streamsize(size));
  return p;
}

// Runs `f`; an exception is accepted only when its message names `name` first.
template <class F>
void expectNamedErrors(const std::string& name, F&& f) {
  try {
    f();
  } catch (const std::exception& e) {
    const std::string w = e.what();
    if (w.rfind(name, 0) != 0) {
      std::fprintf(stderr, "finding: an error that does not name %s: %s\n", name.c_str(), w.c_str());
      std::abort();
    }
  }
}

}  // namespace tvcast::fuzz
