#pragma once
#include <CLI/CLI.hpp>

#include <cstddef>
#include <filesystem>
#include <functional>
#include <optional>
#include <stdexcept>
#include <string>
#include <vector>

#include "core/sequence.h"
#include "output/animation_writer.h"
#include "render/render_settings.h"
#include "study/study.h"

namespace tvcast {

// A command line that cannot mean anything: tvcast exits with code 2 (errors in the inputs: 1).
struct UsageError : std::runtime_error {
  using std::runtime_error::runtime_error;
};

// One subcommand of tvcast: its CLI11 definition (options, --help) and what it does once parsed.
struct Command {
  CLI::App* app = nullptr;
  std::function<int()> run;
};

Command addRenderCommand(CLI::App& tvcast);
Command addInfoCommand(CLI::App& tvcast);
Command addBenchCommand(CLI::App& tvcast);
Command addStoreCommand(CLI::App& tvcast);
Command addExportCommand(CLI::App& tvcast);
Command addSimulateCommand(CLI::App& tvcast);
Command addRegisterCommand(CLI::App& tvcast);
Command addStudyCommand(CLI::App& tvcast);

// The options several commands share, each applied to the study after it is read.
struct StudyOverrides {
  std::optional<std::string> size;          // --size WxH
  std::optional<int> threads;               // --threads N
  std::optional<std::string> memoryBudget;  // --memory-budget SIZE
  std::optional<std::string> store;         // --store DIR
  std::optional<std::string> simd;          // --simd TARGET

  // Adds the options named in `which` ("size", "threads", "budget", "store", "simd") to `cmd`.
  void addTo(CLI::App& cmd, const std::vector<std::string>& which);
  // Applies them; returns the memory budget given (0: none). The budget given on the command line
  // also bounds what the loaders keep of the sources: it becomes the study's out-of-core budget.
  std::size_t applyTo(Study& study) const;
};

// tvcast render's options; tvcast-mpi render takes the same.
struct RenderFlags {
  std::string study;
  std::optional<std::string> method, out, frames, stats, video;
  bool floatFrames = false, noGif = false, viewer = false;
  StudyOverrides overrides;

  // Adds them to `cmd` (STUDY.json, --method, --out, --frames, --float, --stats, --no-gif, --video,
  // --viewer and the overrides).
  void addTo(CLI::App& cmd);
  // The study file with them applied; `opt` gets the animation's options (frames, outputs, budget).
  Study load(AnimationOptions& opt) const;
};

// The whole of `text` as an int; UsageError "<flag>: expected <expected>, got '<whole>'" otherwise.
int wholeNumber(const std::string& text, const std::string& flag, const std::string& expected, const std::string& whole);
// "bf-sl1", ... (UsageError naming `flag` otherwise).
Method methodNamed(const std::string& name, const std::string& flag);
// A NIfTI file, a DICOM file or a DICOM folder, read whole.
Sequence loadImage(const std::string& path);
bool isNifti(const std::string& path);
bool isDicom(const std::string& path);

}  // namespace tvcast
