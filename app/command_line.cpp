#include "command_line.h"

#include <algorithm>

#include "core/memory.h"
#include "render/sample_kernel.h"
#include "dicom_loader.h"
#include "nifti_loader.h"

namespace tvcast {

namespace {

void applySize(const std::string& size, Study& study) {
  const auto x = size.find('x');
  if (x == std::string::npos) throw UsageError("--size: expected WxH, got '" + size + "'");
  study.width = wholeNumber(size.substr(0, x), "--size", "WxH", size);
  study.height = wholeNumber(size.substr(x + 1), "--size", "WxH", size);
  if (study.width < 1 || study.height < 1 || study.width > kMaxImageSide || study.height > kMaxImageSide)
    throw UsageError("--size: each side must be in [1, " + std::to_string(kMaxImageSide) + "]");
}

}  // namespace

int wholeNumber(const std::string& text, const std::string& flag, const std::string& expected, const std::string& whole) {
  try {
    std::size_t used = 0;
    const int v = std::stoi(text, &used);
    if (used == text.size()) return v;
  } catch (const std::exception&) {
  }
  throw UsageError(flag + ": expected " + expected + ", got '" + whole + "'");
}

void StudyOverrides::addTo(CLI::App& cmd, const std::vector<std::string>& which) {
  auto has = [&](const char* name) { return std::find(which.begin(), which.end(), name) != which.end(); };
  if (has("size")) cmd.add_option("--size", size, "image size in pixels (default: the study's, else 800x800)")->type_name("WxH");
  if (has("threads"))
    cmd.add_option("--threads", threads, "worker threads, 0 = all cores (default: the study's, else 0)")
        ->type_name("N")
        ->check(CLI::Range(0, 1024));
  if (has("budget"))
    cmd.add_option("--memory-budget", memoryBudget,
                   "render out of core from the study's block store (built on first use) within SIZE bytes "
                   "(e.g. 512M, 2G; also the study's out_of_core.memory_budget)")
        ->type_name("SIZE");
  if (has("store"))
    cmd.add_option("--store", store,
                   "the block store's folder (default: the study's out_of_core.store, else out/<study name>/store)")
        ->type_name("DIR");
  if (has("simd"))
    cmd.add_option("--simd", simd,
                   "the sampling kernel's SIMD target: best (default), or one the CPU runs (AVX3, AVX2, SSE4); "
                   "every target gives the same frames")
        ->type_name("TARGET");
}

std::size_t StudyOverrides::applyTo(Study& study) const {
  if (size) applySize(*size, study);
  if (threads) study.render.threads = *threads;
  std::size_t budget = 0;
  if (memoryBudget) {
    try {
      budget = parseByteSize(*memoryBudget, "--memory-budget");
    } catch (const std::invalid_argument& e) {
      throw UsageError(e.what());
    }
    if (!study.outOfCore) study.outOfCore = OutOfCoreSpec{};
    study.outOfCore->memoryBudget = budget;
  }
  if (store) {
    if (!study.outOfCore) study.outOfCore = OutOfCoreSpec{};
    study.outOfCore->store = std::filesystem::path(*store);
  }
  if (simd) {
    try {
      useSampleKernelTarget(*simd);
    } catch (const std::invalid_argument& e) {
      throw UsageError(std::string("--simd: ") + e.what());
    }
  }
  return budget;
}

Method methodNamed(const std::string& name, const std::string& flag) {
  Method m;
  if (!parseMethod(name, m))
    throw UsageError(flag + ": unknown method '" + name + "' (bf-sl1, bf-sl2, coh-sl1, coh-sl2, coh-sl3, simul)");
  return m;
}

bool isNifti(const std::string& p) {
  auto ends = [&](const std::string& e) { return p.size() > e.size() && p.compare(p.size() - e.size(), e.size(), e) == 0; };
  return ends(".nii") || ends(".nii.gz");
}

bool isDicom(const std::string& p) {
  return std::filesystem::is_directory(p) || (p.size() > 4 && p.compare(p.size() - 4, 4, ".dcm") == 0);
}

Sequence loadImage(const std::string& path) {
  if (isDicom(path)) return loadDicom(path, "", inputMemoryLimit());
  if (isNifti(path)) return loadNifti(path, inputMemoryLimit());
  throw UsageError(path + ": expected a NIfTI file (.nii, .nii.gz), a DICOM file (.dcm) or a DICOM folder");
}

}  // namespace tvcast
