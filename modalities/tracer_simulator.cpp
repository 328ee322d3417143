#include "tracer_simulator.h"

#include <glm/gtc/matrix_transform.hpp>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <fstream>
#include <nlohmann/json.hpp>
#include <random>
#include <stdexcept>

#include "nifti_writer.h"

namespace tvcast {

std::vector<FrameTiming> TracerSimulation::timing() const {
  std::vector<FrameTiming> t;
  double start = 0.0;
  for (int f = 0; f < frames; ++f) {
    // SPECT: 30 s, 60 s, then 120 s frames by thirds; PET: 10 s, 60 s, then 300 s.
    const int third = (3 * f) / std::max(frames, 1);
    const double d = kind == Kind::SPECT ? (third == 0 ? 30.0 : third == 1 ? 60.0 : 120.0)
                                         : (third == 0 ? 10.0 : third == 1 ? 60.0 : 300.0);
    t.push_back({start, d});
    start += d;
  }
  return t;
}

double TracerSimulation::activity(const std::string& region, double t) const {
  auto has = [&](const char* s) { return region.find(s) != std::string::npos; };
  double a0 = 1.0;  // cortical grey matter
  if (has("Cerebelum") || has("Vermis")) a0 = 0.9;
  if (has("Caudate") || has("Putamen") || has("Pallidum") || has("Thalamus")) a0 = 1.15;
  if (has("Hippocampus") || has("ParaHippocampal") || has("Amygdala")) a0 = 0.8;
  if (globMatch(lesion, region)) a0 *= lesionUptake;
  // Region-dependent kinetics, deterministic from the name.
  const std::size_t h = std::hash<std::string>{}(region);
  const double tin = kind == Kind::SPECT ? 40.0 + double(h % 40) : 20.0 + double(h % 20);
  const double tout = kind == Kind::SPECT ? 900.0 + double((h / 40) % 900) : 3000.0 + double((h / 40) % 3000);
  const double in = 1.0 - std::exp(-t / tin);
  double focal = 0.0;
  if (!focus.empty() && globMatch(focus, region)) {
    const double peak = focusPeak_s >= 0 ? focusPeak_s : kind == Kind::SPECT ? 300.0 : 1200.0;
    const double width = focusWidth_s > 0 ? focusWidth_s : kind == Kind::SPECT ? 100.0 : 500.0;
    focal = focusGain * std::exp(-0.5 * (t - peak) * (t - peak) / (width * width)) * in;
  }
  return a0 * in * std::exp(-t / tout) + focal;
}

namespace {

// Which atlas regions each voxel of the simulated grid holds, and how much of it: per voxel v its
// (label, samples of 27) at occupancy[start[v] .. start[v + 1]), from 3x3x3 samples of the
// atlas's labels (nearest voxel) at the voxel's sub-positions.
struct RegionOccupancy {
  std::vector<std::uint32_t> start;
  std::vector<std::pair<std::uint16_t, std::uint8_t>> occupancy;

  RegionOccupancy(const Volume& atlas, const glm::dmat4& atlasFromSim, int size)
      : start(std::size_t(size) * std::size_t(size) * std::size_t(size) + 1, 0) {
    const Dims ad = atlas.dims();
    std::size_t v = 0;
    for (int k = 0; k < size; ++k)
      for (int j = 0; j < size; ++j)
        for (int i = 0; i < size; ++i, ++v) {
          std::vector<std::pair<std::uint16_t, std::uint8_t>> here;
          for (int s = 0; s < 27; ++s) {
            const glm::dvec3 p(i + (s % 3 - 1) / 3.0, j + ((s / 3) % 3 - 1) / 3.0, k + (s / 9 - 1) / 3.0);
            const glm::dvec3 a(atlasFromSim * glm::dvec4(p, 1.0));
            const int ai = int(std::lround(a.x)), aj = int(std::lround(a.y)), ak = int(std::lround(a.z));
            if (ai < 0 || aj < 0 || ak < 0 || ai >= ad.x || aj >= ad.y || ak >= ad.z) continue;
            const auto label = std::uint16_t(atlas.get(ai, aj, ak));
            if (label == 0) continue;
            auto it = std::find_if(here.begin(), here.end(), [label](const auto& e) { return e.first == label; });
            if (it == here.end()) here.emplace_back(label, 1);
            else ++it->second;
          }
          occupancy.insert(occupancy.end(), here.begin(), here.end());
          start[v + 1] = std::uint32_t(occupancy.size());
        }
  }
};

// The scanner's point-spread function: a separable Gaussian of `fwhm_mm` on a grid of
// `spacing_mm`, with zero outside the grid.
class GaussianBlur {
 public:
  GaussianBlur(double fwhm_mm, double spacing_mm) {
    const double sigma = fwhm_mm / (2.0 * std::sqrt(2.0 * std::log(2.0))) / spacing_mm;
    radius_ = std::max(1, int(std::ceil(3.0 * sigma)));
    kernel_.resize(std::size_t(2 * radius_ + 1));
    double ksum = 0;
    for (int r = -radius_; r <= radius_; ++r)
      ksum += kernel_[std::size_t(r + radius_)] = std::exp(-0.5 * r * r / (sigma * sigma));
    for (auto& w : kernel_) w /= ksum;
  }
  // A cube of `size` voxels, x fastest: x, then y, then z.
  void apply(std::vector<double>& a, int size) const {
    axis(a, 1, size);
    axis(a, std::size_t(size), size);
    axis(a, std::size_t(size) * std::size_t(size), size);
  }

 private:
  void axis(std::vector<double>& a, std::size_t stride, int n) const {
    std::vector<double> out(a.size());
    for (std::size_t base = 0; base < a.size(); ++base) {
      const int pos = int((base / stride) % std::size_t(n));
      double acc = 0;
      for (int r = -radius_; r <= radius_; ++r) {
        const int q = pos + r;
        if (q < 0 || q >= n) continue;
        acc += kernel_[std::size_t(r + radius_)] * a[base + std::size_t(std::ptrdiff_t(r) * std::ptrdiff_t(stride))];
      }
      out[base] = acc;
    }
    a.swap(out);
  }
  int radius_ = 1;
  std::vector<double> kernel_;
};

}  // namespace

Sequence TracerSimulation::run(const Volume& atlas, const AtlasLabels& labels) const {
  if (size < 2 || size > 512) throw std::invalid_argument("simulation size must be in [2, 512]");
  if (frames < 1 || frames > 1000) throw std::invalid_argument("simulation frames must be in [1, 1000]");
  const Dims ad = atlas.dims();
  const glm::dvec3 atlasCentre(atlas.worldFromIndex() * glm::dvec4((ad.x - 1) / 2.0, (ad.y - 1) / 2.0, (ad.z - 1) / 2.0, 1));
  // The simulated grid: centred on the atlas, rotated and shifted against it.
  const glm::dmat4 rot = glm::rotate(glm::dmat4(1.0), glm::radians(rotation_deg), glm::normalize(rotationAxis));
  const glm::dmat4 worldFromIndex = glm::translate(glm::dmat4(1.0), atlasCentre + shift_mm) * rot *
                                    glm::scale(glm::dmat4(1.0), glm::dvec3(spacing_mm)) *
                                    glm::translate(glm::dmat4(1.0), glm::dvec3(-(size - 1) / 2.0));
  const glm::dmat4 atlasFromSim = atlas.indexFromWorld() * worldFromIndex;
  const Dims d{size, size, size};
  const std::size_t nv = d.count();
  const RegionOccupancy regions(atlas, atlasFromSim, size);
  const GaussianBlur psf(fwhm_mm, spacing_mm);
  // Peak activity over regions and frames, for the counts scale.
  const auto times = timing();
  double peak = 0;
  for (const auto& [index, name] : labels.names)
    for (const auto& t : times) peak = std::max(peak, activity(name, t.start_s + 0.5 * t.duration_s));
  if (!(peak > 0)) peak = 1;
  std::vector<Volume> out;
  for (int f = 0; f < frames; ++f) {
    const double t = times[std::size_t(f)].start_s + 0.5 * times[std::size_t(f)].duration_s;
    std::vector<double> regionActivity(65536, 0.0);
    for (const auto& [index, name] : labels.names)
      if (index >= 0 && index < 65536) regionActivity[std::size_t(index)] = activity(name, t);
    std::vector<double> a(nv, 0.0);
    for (std::size_t n = 0; n < nv; ++n)
      for (std::uint32_t e = regions.start[n]; e < regions.start[n + 1]; ++e)
        a[n] += regions.occupancy[e].second / 27.0 * regionActivity[regions.occupancy[e].first];
    psf.apply(a, size);
    std::mt19937 rng(seed * 7919u + std::uint32_t(f));
    Volume frame(d, VoxelType::UInt16, worldFromIndex);
    for (std::size_t n = 0; n < nv; ++n) {
      double c = a[n] / peak * peakCounts;
      if (noise && c > 0) c = double(std::poisson_distribution<long>(c)(rng));
      frame.set(n, std::min(c, 65535.0));
    }
    out.push_back(std::move(frame));
  }
  Sequence s = Sequence::fromFrames(kind == Kind::SPECT ? "simulated SPECT" : "simulated PET", std::move(out), times);
  return s;
}

void writeSimulation(const std::filesystem::path& file, const TracerSimulation& sim, const Volume& atlas,
                     const AtlasLabels& labels) {
  const Sequence s = sim.run(atlas, labels);
  std::vector<Volume> frames;
  for (int f = 0; f < s.frameCount(); ++f) frames.push_back(s.frame(f));
  if (file.has_parent_path()) std::filesystem::create_directories(file.parent_path());
  // Written under temporary names, then moved into place: no half-written output.
  const std::filesystem::path tmpImage = file.string() + ".partial.nii.gz";
  writeNifti(tmpImage, frames, s.timing().size() > 1 ? s.timing()[1].start_s - s.timing()[0].start_s : 1.0);
  nlohmann::json j;
  j["Description"] = "SIMULATED data made by tvcast simulate (no patient data): AAL regions with tracer "
                     "time-activity curves, reduced uptake in " + sim.lesion +
                     (sim.focus.empty() ? std::string() : ", a transient hyperperfusion in " + sim.focus) + ", PSF FWHM " +
                     std::to_string(sim.fwhm_mm) + " mm";
  j["Modality"] = sim.kind == TracerSimulation::Kind::SPECT ? "NM" : "PT";
  j["FrameTimesStart"] = nlohmann::json::array();
  j["FrameDuration"] = nlohmann::json::array();
  for (const auto& t : s.timing()) {
    j["FrameTimesStart"].push_back(t.start_s);
    j["FrameDuration"].push_back(t.duration_s);
  }
  j["Units"] = "counts";
  j["NoiseSeed"] = sim.noise ? nlohmann::json(sim.seed) : nlohmann::json(nullptr);
  std::string stem = file.filename().string();
  for (const char* ext : {".nii.gz", ".nii"})
    if (stem.size() > std::strlen(ext) && stem.compare(stem.size() - std::strlen(ext), std::strlen(ext), ext) == 0)
      stem.resize(stem.size() - std::strlen(ext));
  const std::filesystem::path sidecar = file.parent_path() / (stem + ".json");
  const std::filesystem::path tmpSidecar = sidecar.string() + ".partial";
  {
    std::ofstream o(tmpSidecar);
    o << j.dump(2) << "\n";
    if (!o) throw std::runtime_error(sidecar.string() + ": cannot write the sidecar");
  }
  std::filesystem::rename(tmpSidecar, sidecar);
  std::filesystem::rename(tmpImage, file);
}

}  // namespace tvcast
