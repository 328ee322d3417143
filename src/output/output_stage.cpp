#include "output/output_stage.h"

#include <algorithm>

#include <unistd.h>

#include <stdexcept>

namespace tvcast {

namespace fs = std::filesystem;

OutputStage::OutputStage(const fs::path& outDir) : outDir_(outDir) {
  std::error_code ec;
  if (!fs::exists(outDir_)) {
    fs::create_directories(outDir_, ec);
    if (ec) throw std::runtime_error(outDir_.string() + ": cannot create the output folder: " + ec.message());
    createdOutDir_ = true;
  } else if (!fs::is_directory(outDir_)) {
    throw std::runtime_error(outDir_.string() + ": the output path exists and is not a folder");
  }
  lock_ = std::make_unique<FolderLock>(outDir_, "the output folder " + outDir_.string());
  // Holding the lock, no other run stages here: every staging folder left is a dead run's.
  for (const auto& e : fs::directory_iterator(outDir_, ec))
    if (e.path().filename().string().rfind(".tvcast-partial-", 0) == 0) fs::remove_all(e.path(), ec);
  stage_ = outDir_ / (".tvcast-partial-" + std::to_string(::getpid()));
  fs::remove_all(stage_, ec);
  fs::create_directory(stage_, ec);
  if (ec) throw std::runtime_error(stage_.string() + ": cannot create a staging folder: " + ec.message());
}

OutputStage::~OutputStage() {
  std::error_code ec;
  fs::remove_all(stage_, ec);
  lock_.reset();
  if (!committed_ && createdOutDir_) fs::remove(outDir_, ec);  // only if still empty
}

fs::path OutputStage::path(const std::string& name) {
  if (std::find(names_.begin(), names_.end(), name) == names_.end()) names_.push_back(name);  // asked again: once
  return stage_ / name;
}

void OutputStage::commit() {
  for (const auto& n : names_) {
    std::error_code ec;
    fs::rename(stage_ / n, outDir_ / n, ec);
    if (ec) throw std::runtime_error((outDir_ / n).string() + ": cannot move into place: " + ec.message());
  }
  committed_ = true;
}

}  // namespace tvcast
