// tvcast study --bids DATASET --subject S ... -o STUDY.json: a study of a BIDS dataset's PET or
// BOLD image fused over the subject's anatomical image, the first registered onto the second.
#include <cstdio>
#include <memory>

#include "bids_dataset.h"
#include "command_line.h"
#include "core/atomic_file.h"
#include "render/index_ray.h"
#include "core/memory.h"
#include "nifti_loader.h"
#include "rigid_registration.h"
#include "transform_io.h"

namespace tvcast {

namespace {

struct StudyOptions {
  std::string bids, out;
  BidsQuery query;
  std::string registration = "rigid";  // rigid | affine | none
  int levels = 3;
};

// The frames' mean, float: what a summed PET or a mean EPI is for registration (the early frames
// of a dynamic PET hold little activity).
Volume meanFrame(const Sequence& s) {
  Volume mean(s.dims(), VoxelType::Float32, s.worldFromIndex());
  float* m = mean.data<float>();
  Volume frame;
  for (int f = 0; f < s.frameCount(); ++f) {
    s.frameInto(f, frame);
    for (std::size_t v = 0; v < s.dims().count(); ++v) m[v] += float(frame.get(v) / s.frameCount());
  }
  return mean;
}

// Registers the dynamic image (its mean) onto the anatomical one; writes the transform, world
// (the anatomy's physical space) to the dynamic image's, whole or not at all.
void registerOnto(const BidsImage& fixed, const BidsImage& moving, const StudyOptions& o, const std::filesystem::path& tfm) {
  const Sequence f = loadNifti(fixed.file, inputMemoryLimit()), m = loadNifti(moving.file, inputMemoryLimit());
  RegistrationOptions ro;
  ro.affine = o.registration == "affine";
  ro.levels = o.levels;
  const RegistrationResult r = registerVolumes(f.frame(0), meanFrame(m), ro);
  const std::filesystem::path partial = tfm.parent_path() / (tfm.stem().string() + ".partial" + tfm.extension().string());
  try {
    writeTransformFile(partial, r.fixedToMoving);
    std::filesystem::rename(partial, tfm);
  } catch (...) {
    std::error_code ec;
    std::filesystem::remove(partial, ec);
    throw;
  }
  std::printf("%s registration of %s (mean of %d frames) onto %s: Mattes MI %.4f -> %.4f, %d iterations; wrote %s\n",
              o.registration.c_str(), moving.file.filename().c_str(), m.frameCount(), fixed.file.filename().c_str(),
              r.metricBefore, r.metricAfter, r.iterations, tfm.string().c_str());
}

nlohmann::json dynamicModality(const BidsImage& img) {
  const int frames = readNiftiHeader(img.file).frames;
  const std::vector<FrameTiming> timing = bidsFrameTiming(img, frames);
  nlohmann::json source = {{"nifti", img.file.string()}, {"frame_times_s", nlohmann::json::array()},
                           {"frame_durations_s", nlohmann::json::array()}};
  for (const auto& t : timing) {
    source["frame_times_s"].push_back(t.start_s);
    source["frame_durations_s"].push_back(t.duration_s);
  }
  if (img.sidecar.contains("Units") && img.sidecar["Units"].is_string()) source["units"] = img.sidecar["Units"];
  const bool pet = img.datatype == "pet";
  return {{"name", pet ? "pet" : "bold"}, {"kind", pet ? "PET" : "fMRI"}, {"source", source}};
}

// A view from the left that the anatomy fills (the dynamic image's grid, often larger, may be cut).
nlohmann::json anatomyCamera(const BidsImage& anat) {
  const NiftiHeader h = readNiftiHeader(anat.file);
  const Box box = gridBox(h.dims).transformed(h.worldFromIndex);  // LPS mm
  CameraSpec spec;
  spec.view = "left";
  const Camera fitted = fitCamera(spec, box.lo, box.hi, 512, 512);  // the study's fit, to the anatomy's box
  return {{"view", spec.view}, {"fov_deg", spec.fovY_deg}, {"center", {fitted.center.x, fitted.center.y, fitted.center.z}},
          {"distance_mm", glm::length(fitted.eye - fitted.center)}};
}

// Writes the transform (when registered) and the study; a folder it made is removed should that fail.
void writeStudy(const StudyOptions& o, const BidsSelection& sel, nlohmann::json study, nlohmann::json dynamic,
                const std::filesystem::path& out) {
  const std::filesystem::path folder = out.parent_path();
  const bool made = !std::filesystem::exists(folder) && std::filesystem::create_directories(folder);
  try {
    checkOutputFile(out, "the study file");
    if (sel.anat && o.registration != "none") {
      const std::filesystem::path tfm = folder / (out.stem().string() + "-to-" + o.query.anat + ".tfm");
      registerOnto(*sel.anat, sel.dynamic, o, tfm);
      dynamic["transform"] = {{"file", tfm.filename().string()}};
    }
    study["modalities"].push_back(dynamic);
    writeFileAtomically(out, study.dump(2) + "\n", "the study file");
  } catch (...) {
    std::error_code ec;
    if (made) std::filesystem::remove(folder, ec);  // only when empty
    throw;
  }
}

int runStudy(const StudyOptions& o) {
  const BidsSelection sel = selectBids(o.bids, o.query);
  const std::filesystem::path out = std::filesystem::absolute(o.out);
  nlohmann::json study = {{"name", sel.dynamic.stem()}, {"modalities", nlohmann::json::array()}, {"fusion", "overlay"},
                          {"camera", {{"view", "left"}}},
                          {"render", {{"method", "coh-sl3"}, {"width", 512}, {"height", 512}}}};
  if (sel.anat) {
    study["modalities"].push_back({{"name", "anat"}, {"kind", "MR"}, {"source", {{"nifti", sel.anat->file.string()}}}});
    study["camera"] = anatomyCamera(*sel.anat);
  }
  writeStudy(o, sel, study, dynamicModality(sel.dynamic), out);
  std::printf("%s: %s%s%s -> %s (tvcast render %s)\n", sel.datasetName.c_str(), sel.dynamic.stem().c_str(),
              sel.anat ? " over " : "", sel.anat ? sel.anat->stem().c_str() : "", out.string().c_str(), o.out.c_str());
  return 0;
}

}  // namespace

Command addStudyCommand(CLI::App& tvcast) {
  auto o = std::make_shared<StudyOptions>();
  CLI::App* cmd = tvcast.add_subcommand(
      "study", "write a study of a BIDS dataset's PET or BOLD image over the subject's anatomy, registered onto it");
  cmd->add_option("--bids", o->bids, "the BIDS dataset's folder (with dataset_description.json)")->type_name("DATASET")->required();
  cmd->add_option("--subject", o->query.subject, "the subject's label (01 or sub-01)")->type_name("S")->required();
  cmd->add_option("--session", o->query.session, "the session's label")->type_name("S");
  cmd->add_option("--task", o->query.task, "the task's label")->type_name("T");
  cmd->add_option("--run", o->query.run, "the run's index")->type_name("R");
  cmd->add_option("--modality", o->query.datatype, "pet | func (default: the one the subject has)")
      ->type_name("pet|func")->check(CLI::IsMember({"pet", "func"}));
  cmd->add_option("--anat", o->query.anat, "the anatomical image's suffix, or none")->type_name("T1w")->capture_default_str();
  cmd->add_option("--register", o->registration, "rigid | affine | none")
      ->type_name("KIND")->check(CLI::IsMember({"rigid", "affine", "none"}))->capture_default_str();
  cmd->add_option("--levels", o->levels, "registration's resolution levels")->type_name("N")->check(CLI::Range(1, 3))->capture_default_str();
  cmd->add_option("-o,--out", o->out, "the study file to write")->type_name("STUDY.json")->required();
  cmd->footer("writes STUDY.json and, registered, STUDY-to-<anat>.tfm beside it; the dataset is only read.");
  return {cmd, [o] { return runStudy(*o); }};
}

}  // namespace tvcast
