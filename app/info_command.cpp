// tvcast info STUDY.json | FILE.nii[.gz] [FILE ...] | DICOM_FOLDER | FILE.dcm: geometry, frames
// with their times, value range and the TRL's figures (the paper's Table 1) per modality.
#include <cstdio>
#include <memory>

#include "command_line.h"
#include "nifti_loader.h"
#include "study/region.h"
#include "study_loader.h"
#include "trl/trl.h"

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
  std::printf("%s: %zu modalities\n", d.study.name.c_str(), d.sequences.size());
  for (std::size_t i = 0; i < d.sequences.size(); ++i) {
    const Sequence& s = d.sequences[i];
    const auto& m = d.study.modalities[i];
    const Dims dm = s.dims();
    const glm::dmat4& w = s.worldFromIndex();
    const glm::dvec3 spacing(glm::length(glm::dvec3(w[0])), glm::length(glm::dvec3(w[1])), glm::length(glm::dvec3(w[2])));
    const ValueRange vr = s.valueRange();
    std::printf("\n%s (%s): %dx%dx%d %s, spacing %.4g x %.4g x %.4g mm, origin (%.4g, %.4g, %.4g) mm\n",
                m.name.c_str(), toString(m.kind).c_str(), dm.x, dm.y, dm.z, toString(s.type()).c_str(), spacing.x,
                spacing.y, spacing.z, w[3].x, w[3].y, w[3].z);
    std::printf("  direction [%.4f %.4f %.4f; %.4f %.4f %.4f; %.4f %.4f %.4f]\n", w[0].x / spacing.x,
                w[1].x / spacing.y, w[2].x / spacing.z, w[0].y / spacing.x, w[1].y / spacing.y, w[2].y / spacing.z,
                w[0].z / spacing.x, w[1].z / spacing.y, w[2].z / spacing.z);
    std::printf("  frames %d, value range [%g, %g] over all frames\n", s.frameCount(), vr.lo, vr.hi);
    for (int f = 0; f < s.frameCount() && f < 8; ++f)
      std::printf("    frame %d: start %.3f s, duration %.3f s\n", f, s.timing()[std::size_t(f)].start_s,
                  s.timing()[std::size_t(f)].duration_s);
    if (s.frameCount() > 8) std::printf("    ... %d frames in all\n", s.frameCount());
    std::vector<std::uint8_t> inside;
    if (const auto region = d.sampleRegion(i)) {
      const CellGrid cells = region->cells(s.dims());
      std::size_t state[3] = {0, 0, 0};
      for (const std::uint8_t c : cells.flag) ++state[c];
      inside = voxelsOfCells(cells, s.dims());
      std::size_t n = 0;
      for (auto v : inside) n += v;
      const double nc = double(cells.flag.size());
      std::printf("  region: cells %.1f%% inside, %.1f%% cut (tested per sample), %.1f%% outside; %zu of %zu voxels "
                  "read (%.1f%%), the others are empty\n",
                  100.0 * double(state[kCellInside]) / nc, 100.0 * double(state[kCellPartial]) / nc,
                  100.0 * double(state[kCellOutside]) / nc, n, inside.size(), 100.0 * double(n) / double(inside.size()));
    }
    if (s.isStatic()) {
      std::printf("  static: kept dense, %zu bytes (no TRL)\n", s.frameBytes());
      continue;
    }
    const Trl trl = Trl::build(s, d.tfs[i], 0.0, d.regions[i] ? &inside : nullptr);
    const std::size_t raw = s.frameBytes() * std::size_t(s.frameCount());
    std::printf("  Table 1: size %dx%dx%d  nb %zu  nf %d  r_sel %.2f  r_coh %.2f  r_occ %.2f\n", dm.x, dm.y, dm.z,
                bytesPerVoxel(s.type()), s.frameCount(), trl.rSel(), trl.rCoh(), trl.rOcc());
    std::printf("  TRL bytes: %zu actual (r_occ %.3f); the paper's Occup(TRL) formula: %zu (r_occ %.3f); frames: %zu\n",
                trl.bytes(), trl.rOcc(), trl.paperBytes(), trl.rOccPaper(), raw);
    std::printf("  changing voxels %zu of %zu (%.1f%%), codes %zu\n", trl.stats().changingVoxels, trl.stats().voxels,
                100.0 * double(trl.stats().changingVoxels) / double(trl.stats().voxels), trl.stats().codes);
    std::printf("  decoded against raw frames (empty changes no contributing cell reads are not coded): max %g, RMS %g\n",
                trl.stats().maxDecodeError, trl.stats().rmsDecodeError);
    auto box = [](const std::optional<Box>& b) {
      if (!b) return std::string("none");
      char t[128];
      std::snprintf(t, sizeof t, "[%g %g %g]..[%g %g %g]", b->lo.x, b->lo.y, b->lo.z, b->hi.x, b->hi.y, b->hi.z);
      return std::string(t);
    };
    std::printf("  temporal boxes (voxel index): non-empty %s, selected %s\n", box(trl.nonEmptyVoxels()).c_str(),
                box(trl.selectedVoxels()).c_str());
  }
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
