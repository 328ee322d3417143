// tvcast info STUDY.json | FILE.nii[.gz] [FILE ...] | DICOM_FOLDER | FILE.dcm: geometry, frames
// with their times, value range and the TRL's figures (the paper's Table 1) per modality.
#include <cstdio>
#include <memory>

#include "command_line.h"
#include "nifti_loader.h"
#include "study_info.h"
#include "study_loader.h"

namespace tvcast {

namespace {

// A study of one data file or DICOM folder (or of a list of per-frame files), for `tvcast info`.
Study dataStudy(const std::vector<std::string>& files) {
  nlohmann::json source;
  std::vector<std::string> absolute;
  for (const auto& f : files) absolute.push_back(std::filesystem::absolute(f).string());
  const bool dicom = isDicom(files[0]);
  if (dicom) source["dicom"] = absolute[0];
  else if (files.size() == 1) source["nifti"] = absolute[0];
  else source["frames"] = absolute;
  const bool dynamic = !dicom && (files.size() > 1 || readNiftiHeader(files[0]).frames > 1);
  nlohmann::json j = {{"name", std::filesystem::path(files[0]).filename().string()},
                      {"modalities", {{{"kind", dynamic ? "fMRI" : "MR"}, {"source", source}}}}};
  return Study::parse(j, std::filesystem::path(files[0]).parent_path() / "(data file)");
}

int runInfo(const std::vector<std::string>& args) {
  const bool data = isNifti(args[0]) || isDicom(args[0]);
  if (!data && args.size() != 1) throw UsageError("info: expected one study file");
  const LoadedStudy d = loadStudy(data ? dataStudy(args) : Study::load(args[0]));
  std::fputs(studyInfoText(studyInfo(d)).c_str(), stdout);
  return 0;
}

}  // namespace

Command addInfoCommand(CLI::App& tvcast) {
  auto files = std::make_shared<std::vector<std::string>>();
  CLI::App* cmd = tvcast.add_subcommand(
      "info", "geometry, frames with times, value range, TRL (the paper's Table 1) of a study or of data files");
  cmd->add_option("FILES", *files, "STUDY.json | FILE.nii[.gz] [FILE ...] | DICOM_FOLDER | FILE.dcm")->required();
  return {cmd, [files] { return runInfo(*files); }};
}

}  // namespace tvcast
