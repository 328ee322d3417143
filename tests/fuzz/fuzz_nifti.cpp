// The NIfTI header and data checks and the loader (through ITK), under a 64 MiB input limit.
#include "fuzz_target.h"
#include "nifti_loader.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const auto file = tvcast::fuzz::inputFile(data, size, ".nii");
  tvcast::fuzz::expectNamedErrors(file.string(), [&] {
    const tvcast::Sequence s = tvcast::loadNifti(file, std::size_t(64) << 20);
    for (int f = 0; f < s.frameCount(); ++f) (void)s.frame(f);
  });
  std::filesystem::remove(file);
  return 0;
}
