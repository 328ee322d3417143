#pragma once
#include <filesystem>
#include <memory>
#include <vector>

#include "core/folder_lock.h"

namespace tvcast {

// Outputs are written into a hidden staging folder inside the output folder and moved into place
// by commit(); a run that fails (or throws) before commit() leaves no file behind. The folder is
// locked (flock on the folder) while the stage lives: a second process refuses it, and the
// staging folders that runs which died left behind are removed.
class OutputStage {
 public:
  explicit OutputStage(const std::filesystem::path& outDir);
  ~OutputStage();
  OutputStage(const OutputStage&) = delete;
  OutputStage& operator=(const OutputStage&) = delete;

  // Where to write `name`; it is moved to outDir/name on commit().
  std::filesystem::path path(const std::string& name);
  // The staging folder itself (other processes write frames into it: tvcast-mpi).
  const std::filesystem::path& dir() const { return stage_; }
  void commit();

 private:
  std::filesystem::path outDir_, stage_;
  std::unique_ptr<FolderLock> lock_;
  std::vector<std::string> names_;
  bool createdOutDir_ = false;
  bool committed_ = false;
};

}  // namespace tvcast
