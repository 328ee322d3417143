#include "study_info.h"

#include <cstdio>

#include "study/region.h"
#include "trl/trl.h"

namespace tvcast {

namespace {

nlohmann::json boxJson(const std::optional<Box>& b) {
  if (!b) return nullptr;
  return {{"lo", {b->lo.x, b->lo.y, b->lo.z}}, {"hi", {b->hi.x, b->hi.y, b->hi.z}}};
}

nlohmann::json geometryJson(const Sequence& s) {
  const glm::dmat4& w = s.worldFromIndex();
  const glm::dvec3 spacing(glm::length(glm::dvec3(w[0])), glm::length(glm::dvec3(w[1])), glm::length(glm::dvec3(w[2])));
  nlohmann::json direction = nlohmann::json::array();
  for (int r = 0; r < 3; ++r) direction.push_back({w[0][r] / spacing.x, w[1][r] / spacing.y, w[2][r] / spacing.z});
  return {{"dims", {s.dims().x, s.dims().y, s.dims().z}},
          {"voxel_type", toString(s.type())},
          {"spacing_mm", {spacing.x, spacing.y, spacing.z}},
          {"origin_mm", {w[3].x, w[3].y, w[3].z}},
          {"direction", direction}};
}

// Cells inside, cut and outside the modality's region, and the voxels the TRL reads.
nlohmann::json regionJson(const CellGrid& cells, const std::vector<std::uint8_t>& inside) {
  std::size_t state[3] = {0, 0, 0};
  for (const std::uint8_t c : cells.flag) ++state[c];
  std::size_t n = 0;
  for (auto v : inside) n += v;
  const double nc = double(cells.flag.size());
  return {{"cells_inside", double(state[kCellInside]) / nc},
          {"cells_cut", double(state[kCellPartial]) / nc},
          {"cells_outside", double(state[kCellOutside]) / nc},
          {"voxels_read", n},
          {"voxels", inside.size()}};
}

nlohmann::json trlJson(const Trl& trl, const Sequence& s) {
  return {{"bytes_per_voxel", bytesPerVoxel(s.type())},
          {"r_sel", trl.rSel()},
          {"r_coh", trl.rCoh()},
          {"r_occ", trl.rOcc()},
          {"trl_bytes", trl.bytes()},
          {"paper_bytes", trl.paperBytes()},
          {"r_occ_paper", trl.rOccPaper()},
          {"frame_bytes", s.frameBytes() * std::size_t(s.frameCount())},
          {"changing_voxels", trl.stats().changingVoxels},
          {"voxels", trl.stats().voxels},
          {"codes", trl.stats().codes},
          {"decode_error_max", trl.stats().maxDecodeError},
          {"decode_error_rms", trl.stats().rmsDecodeError},
          {"non_empty_voxels", boxJson(trl.nonEmptyVoxels())},
          {"selected_voxels", boxJson(trl.selectedVoxels())}};
}

}  // namespace

nlohmann::json studyInfo(const LoadedStudy& d) {
  nlohmann::json out = {{"name", d.study.name}, {"frames", d.frames()}, {"modalities", nlohmann::json::array()}};
  for (std::size_t i = 0; i < d.sequences.size(); ++i) {
    const Sequence& s = d.sequences[i];
    nlohmann::json m = geometryJson(s);
    m["name"] = d.study.modalities[i].name;
    m["kind"] = toString(d.study.modalities[i].kind);
    const ValueRange vr = s.valueRange();
    m["value_range"] = {vr.lo, vr.hi};
    if (!s.units().empty()) m["units"] = s.units();
    m["frames"] = s.frameCount();
    m["frame_times"] = nlohmann::json::array();
    for (const FrameTiming& t : s.timing()) m["frame_times"].push_back({{"start_s", t.start_s}, {"duration_s", t.duration_s}});
    std::vector<std::uint8_t> inside;
    if (const auto region = d.sampleRegion(i)) {
      const CellGrid cells = region->cells(s.dims());
      inside = voxelsOfCells(cells, s.dims());
      m["region"] = regionJson(cells, inside);
    }
    if (s.isStatic()) {
      m["static_bytes"] = s.frameBytes();
    } else {
      const Trl trl = Trl::build(s, d.tfs[i], 0.0, d.regions[i] ? &inside : nullptr);
      m["trl"] = trlJson(trl, s);
    }
    out["modalities"].push_back(std::move(m));
  }
  return out;
}

namespace {

std::string format(const char* fmt, auto... args) {
  char buf[512];
  std::snprintf(buf, sizeof buf, fmt, args...);
  return buf;
}

std::string boxText(const nlohmann::json& b) {
  if (b.is_null()) return "none";
  return format("[%g %g %g]..[%g %g %g]", b["lo"][0].get<double>(), b["lo"][1].get<double>(), b["lo"][2].get<double>(),
                b["hi"][0].get<double>(), b["hi"][1].get<double>(), b["hi"][2].get<double>());
}

std::string trlText(const nlohmann::json& m) {
  const auto& t = m["trl"];
  const auto d = [&](const char* k) { return t[k].get<double>(); };
  const auto z = [&](const char* k) { return t[k].get<std::size_t>(); };
  std::string s;
  s += format("  Table 1: size %dx%dx%d  nb %zu  nf %d  r_sel %.2f  r_coh %.2f  r_occ %.2f\n", m["dims"][0].get<int>(),
              m["dims"][1].get<int>(), m["dims"][2].get<int>(), z("bytes_per_voxel"), m["frames"].get<int>(), d("r_sel"),
              d("r_coh"), d("r_occ"));
  s += format("  TRL bytes: %zu actual (r_occ %.3f); the paper's Occup(TRL) formula: %zu (r_occ %.3f); frames: %zu\n",
              z("trl_bytes"), d("r_occ"), z("paper_bytes"), d("r_occ_paper"), z("frame_bytes"));
  s += format("  changing voxels %zu of %zu (%.1f%%), codes %zu\n", z("changing_voxels"), z("voxels"),
              100.0 * d("changing_voxels") / d("voxels"), z("codes"));
  s += format("  decoded against raw frames (empty changes no contributing cell reads are not coded): max %g, RMS %g\n",
              d("decode_error_max"), d("decode_error_rms"));
  s += "  temporal boxes (voxel index): non-empty " + boxText(t["non_empty_voxels"]) + ", selected " +
       boxText(t["selected_voxels"]) + "\n";
  return s;
}

std::string modalityText(const nlohmann::json& m) {
  const auto v = [&](const char* k, int a) { return m[k][a].get<double>(); };
  std::string s = format("\n%s (%s): %dx%dx%d %s, spacing %.4g x %.4g x %.4g mm, origin (%.4g, %.4g, %.4g) mm\n",
                         m["name"].get<std::string>().c_str(), m["kind"].get<std::string>().c_str(), m["dims"][0].get<int>(),
                         m["dims"][1].get<int>(), m["dims"][2].get<int>(), m["voxel_type"].get<std::string>().c_str(),
                         v("spacing_mm", 0), v("spacing_mm", 1), v("spacing_mm", 2), v("origin_mm", 0), v("origin_mm", 1),
                         v("origin_mm", 2));
  const auto& dir = m["direction"];
  s += format("  direction [%.4f %.4f %.4f; %.4f %.4f %.4f; %.4f %.4f %.4f]\n", dir[0][0].get<double>(), dir[0][1].get<double>(),
              dir[0][2].get<double>(), dir[1][0].get<double>(), dir[1][1].get<double>(), dir[1][2].get<double>(),
              dir[2][0].get<double>(), dir[2][1].get<double>(), dir[2][2].get<double>());
  const int frames = m["frames"].get<int>();
  s += format("  frames %d, value range [%g, %g] over all frames\n", frames, v("value_range", 0), v("value_range", 1));
  for (int f = 0; f < frames && f < 8; ++f)
    s += format("    frame %d: start %.3f s, duration %.3f s\n", f, m["frame_times"][f]["start_s"].get<double>(),
                m["frame_times"][f]["duration_s"].get<double>());
  if (frames > 8) s += format("    ... %d frames in all\n", frames);
  if (m.contains("region")) {
    const auto& r = m["region"];
    s += format("  region: cells %.1f%% inside, %.1f%% cut (tested per sample), %.1f%% outside; %zu of %zu voxels "
                "read (%.1f%%), the others are empty\n",
                100.0 * r["cells_inside"].get<double>(), 100.0 * r["cells_cut"].get<double>(),
                100.0 * r["cells_outside"].get<double>(), r["voxels_read"].get<std::size_t>(), r["voxels"].get<std::size_t>(),
                100.0 * r["voxels_read"].get<double>() / r["voxels"].get<double>());
  }
  if (m.contains("static_bytes")) s += format("  static: kept dense, %zu bytes (no TRL)\n", m["static_bytes"].get<std::size_t>());
  else s += trlText(m);
  return s;
}

}  // namespace

std::string studyInfoText(const nlohmann::json& info) {
  std::string s = format("%s: %zu modalities\n", info["name"].get<std::string>().c_str(), info["modalities"].size());
  for (const auto& m : info["modalities"]) s += modalityText(m);
  return s;
}

}  // namespace tvcast
