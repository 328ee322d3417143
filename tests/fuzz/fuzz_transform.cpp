// The ITK transform reader (text .tfm) and the geometry check a study applies to its result.
#include "core/volume.h"
#include "fuzz_target.h"
#include "transform_io.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const auto file = tvcast::fuzz::inputFile(data, size, ".tfm");
  tvcast::fuzz::expectNamedErrors(file.string(), [&] { (void)tvcast::geometryProblem(tvcast::readTransformFile(file)); });
  std::filesystem::remove(file);
  return 0;
}
