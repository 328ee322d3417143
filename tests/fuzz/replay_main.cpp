// Replays files through a harness without libFuzzer (built with the project's compiler, run by
// ctest): `fuzz_replay_<name> [--with-seeds] FILE|DIR ...` feeds every file (a folder's, sorted;
// with --with-seeds also the seeds the harness writes itself) to LLVMFuzzerTestOneInput once and
// says how many. A finding aborts, so the test fails. `--write-seeds DIR` only writes the seeds.
#include <algorithm>
#include <cstdio>
#include <fstream>
#include <iterator>
#include <vector>

#include "fuzz_target.h"

namespace tvcast::fuzz {
__attribute__((weak)) void writeSeeds(const std::filesystem::path& dir);
}

int main(int argc, char** argv) {
  namespace fs = std::filesystem;
  if (argc == 3 && std::string(argv[1]) == "--write-seeds") {
    if (!tvcast::fuzz::writeSeeds) {
      std::fprintf(stderr, "this harness has no seed writer\n");
      return 2;
    }
    tvcast::fuzz::writeSeeds(argv[2]);
    return 0;
  }
  std::vector<fs::path> files;
  fs::path seeds;
  for (int i = 1; i < argc; ++i) {
    if (std::string(argv[i]) == "--with-seeds") {
      if (!tvcast::fuzz::writeSeeds) continue;
      seeds = fs::temp_directory_path() / ("tvcast-seeds-" + std::to_string(::getpid()));
      tvcast::fuzz::writeSeeds(seeds);
      for (const auto& e : fs::directory_iterator(seeds)) files.push_back(e.path());
    } else if (!fs::exists(argv[i])) {
      continue;  // a harness whose seeds are all written (no committed corpus folder)
    } else if (fs::is_directory(argv[i])) {
      for (const auto& e : fs::directory_iterator(argv[i]))
        if (e.is_regular_file()) files.push_back(e.path());
    } else {
      files.emplace_back(argv[i]);
    }
  }
  std::sort(files.begin(), files.end());
  if (files.empty()) {
    std::fprintf(stderr, "no input to replay\n");
    return 2;
  }
  // The seeds are read into memory before the harness runs; their folder goes afterwards.
  for (const auto& f : files) {
    std::ifstream in(f, std::ios::binary);
    const std::vector<char> bytes((std::istreambuf_iterator<char>(in)), {});
    LLVMFuzzerTestOneInput(reinterpret_cast<const std::uint8_t*>(bytes.data()), bytes.size());
  }
  if (!seeds.empty()) fs::remove_all(seeds);
  std::printf("replayed %zu inputs\n", files.size());
  return 0;
}
