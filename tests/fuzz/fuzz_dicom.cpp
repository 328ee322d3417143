// The DICOM entry point: a file as a study's "dicom" source names it (GDCM reads it in a child
// first, core/child_probe.h), under a 64 MiB input limit.
#include "dicom_loader.h"
#include "fuzz_target.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const auto file = tvcast::fuzz::inputFile(data, size, ".dcm");
  tvcast::fuzz::expectNamedErrors(file.string(), [&] { (void)tvcast::loadDicom(file, "", std::size_t(64) << 20).frame(0); });
  std::filesystem::remove(file);
  return 0;
}
