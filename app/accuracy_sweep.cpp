#include "accuracy_sweep.h"

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <limits>

#include "bench.h"
#include "core/parallel.h"
#include "core/seconds_since.h"
#include "output/animation.h"
#include "output/image_error.h"
#include "output/image_io.h"
#include "output/view_segments.h"
#include "render/renderer.h"

namespace tvcast {

namespace {
using Clock = std::chrono::steady_clock;

struct Setting {
  std::string knob, value;
  RenderSettings render;
  double epsilon = 0;  // fraction of the value range
  int downscale = 1;   // the image is rendered this many times smaller on each side
};

// A smaller image brought to w x h by nearest-pixel lookup, to compare with the reference.
Image upsampled(const Image& im, int w, int h) {
  if (im.width == w && im.height == h) return im;
  Image out(w, h);
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x)
      out.at(x, y) = im.at(std::min(im.width - 1, x * im.width / w), std::min(im.height - 1, y * im.height / h));
  return out;
}

double finestSpacing(const LoadedStudy& s) {
  double out = std::numeric_limits<double>::infinity();
  for (const auto& q : s.sequences) {
    const glm::dmat4& w = q.worldFromIndex();
    for (int a = 0; a < 3; ++a) out = std::min(out, glm::length(glm::dvec3(w[a])));
  }
  return out;
}

std::string fmt(double v) {
  char b[32];
  std::snprintf(b, sizeof b, "%g", v);
  return b;
}

// The reference: brute force on the raw frames, a step of 1/8 of the finest voxel spacing, no early
// termination, trilinear; its description goes into `out`.
std::vector<RgbImage> renderReference(const LoadedStudy& memory, const Camera& camera, nlohmann::json& out) {
  const Study& study = memory.study;
  const int frames = memory.frames();
  std::vector<RgbImage> reference;
  Scene raw = memory.makeScene();
  for (std::size_t i = 0; i < raw.modalities.size(); ++i) raw.modalities[i].decoded = memory.sequences[i];
  RenderSettings rs = study.render;
  rs.method = Method::BfSl1;
  rs.step_mm = finestSpacing(memory) / 8.0;
  rs.maxOpacity = 1.0f;
  rs.interpolation = Interpolation::Trilinear;
  const auto t0 = Clock::now();
  double pp = 0;
  renderSegments(raw, viewSegments(memory, camera, 0, frames - 1), rs,
                 [&](int, const Image& im, const FrameStats&) {
                   reference.push_back(RgbImage::over(im, study.output.background));
                 },
                 pp);
  out["reference"] = {{"method", "bf-sl1 on the raw frames"}, {"step_mm", rs.step_mm}, {"max_opacity", 1.0},
                      {"interpolation", "trilinear"}, {"seconds", secondsSince(t0)}};
  return reference;
}

// One knob at a time around the study's settings.
std::vector<Setting> sweepSettings(const Study& study, const SweepOptions& opt) {
  std::vector<Setting> settings;
  const RenderSettings base = study.render;
  settings.push_back({"base", "study", base, 0.0});
  const std::vector<double> steps = opt.quick ? std::vector<double>{2.0} : std::vector<double>{0.5, 2.0, 4.0};
  for (double f : steps) {
    Setting s{"step_mm", fmt(base.step_mm * f), base, 0.0};
    s.render.step_mm = base.step_mm * f;
    settings.push_back(s);
  }
  const std::vector<float> opacities = opt.quick ? std::vector<float>{0.9f} : std::vector<float>{0.9f, 0.95f, 1.0f};
  for (float a : opacities) {
    if (a == base.maxOpacity) continue;
    Setting s{"max_opacity", fmt(a), base, 0.0};
    s.render.maxOpacity = a;
    settings.push_back(s);
  }
  {
    Setting s{"interpolation", base.interpolation == Interpolation::Trilinear ? "nearest" : "trilinear", base, 0.0};
    s.render.interpolation = base.interpolation == Interpolation::Trilinear ? Interpolation::Nearest : Interpolation::Trilinear;
    settings.push_back(s);
  }
  {
    Setting s{"jitter", base.jitter ? "off" : "on", base, 0.0};
    s.render.jitter = !base.jitter;
    settings.push_back(s);
  }
  const std::vector<double> epsilons = opt.quick ? std::vector<double>{0.04} : std::vector<double>{0.01, 0.04, 0.1};
  for (double e : epsilons) settings.push_back({"epsilon", fmt(e), base, e});
  for (int d : opt.quick ? std::vector<int>{2} : std::vector<int>{2, 4}) {
    if (study.width / d < 1 || study.height / d < 1) continue;
    settings.push_back({"image_size", std::to_string(study.width / d) + "x" + std::to_string(study.height / d), base, 0.0, d});
  }
  return settings;
}

// |image - reference| at 8x, opaque, for the report.
void writeErrorImage(const std::filesystem::path& file, const RgbImage& reference, const RgbImage& image) {
  Image out(image.width, image.height);
  for (std::size_t p = 0; p < out.pixels.size(); ++p) {
    const glm::vec3 e = glm::min(glm::abs(image.pixels[p] - reference.pixels[p]) * 8.0f, glm::vec3(1.0f));
    out.pixels[p] = {e.x, e.y, e.z, 1.0f};
  }
  std::filesystem::create_directories(file.parent_path());
  writePng(file, out, glm::dvec3(0.0));
}

// Every method at one setting, timed (the TRL included) and compared with the reference.
void sweepPoint(const LoadedStudy& memory, const Setting& set, const std::vector<Method>& methods,
                const std::vector<RgbImage>& reference, const glm::dvec3& lo, const glm::dvec3& hi,
                const SweepOptions& opt, nlohmann::json& points) {
  const Study& study = memory.study;
  const auto t0 = Clock::now();
  const Scene scene = memory.makeScene(set.epsilon);
  const double trl_s = secondsSince(t0);
  const Camera cam = fitCamera(study.camera, lo, hi, std::max(1, study.width / set.downscale),
                               std::max(1, study.height / set.downscale));
  const std::vector<ViewSegment> segments = viewSegments(memory, cam, 0, memory.frames() - 1);
  std::vector<std::uint64_t> bfHashes;
  for (Method m : methods) {
    RenderSettings rs = set.render;
    rs.method = m;
    double total = trl_s;
    std::vector<ImageError> errors;
    std::vector<std::uint64_t> hashes;
    // The study's step with the jitter on and off: the error images of the report.
    const bool errorImage = !opt.errorImages.empty() && m == Method::BfSl1 && (set.knob == "base" || set.knob == "jitter");
    renderSegments(scene, segments, rs, [&](int f, const Image& im, const FrameStats& st) {
      total += st.seconds;
      hashes.push_back(imageHash(im));
      const RgbImage rgb = RgbImage::over(upsampled(im, study.width, study.height), study.output.background);
      errors.push_back(ImageError::between(reference[std::size_t(f)], rgb));
      if (errorImage && f == 0)
        writeErrorImage(opt.errorImages / (std::string("error-jitter-") + (rs.jitter ? "on" : "off") + ".png"),
                        reference[0], rgb);
    }, total);
    if (bfHashes.empty()) bfHashes = hashes;  // the first method run is the setting's BF-SL1
    double psnr = 0, minPsnr = ImageError::kPerfect, ssim = 0, maxAbs = 0, structured = 0;
    for (const auto& e : errors) {
      structured += e.structured / double(errors.size());
      psnr += e.psnr_dB / double(errors.size());
      minPsnr = std::min(minPsnr, e.psnr_dB);
      ssim += e.ssim / double(errors.size());
      maxAbs = std::max(maxAbs, e.maxAbs);
    }
    points.push_back({{"knob", set.knob}, {"value", set.value}, {"method", toString(m)},
                      {"total_s", total}, {"trl_s", trl_s}, {"psnr_db", psnr}, {"min_psnr_db", minPsnr},
                      {"ssim", ssim}, {"max_abs", maxAbs}, {"structured_error", structured},
                      {"identical_to_bf_sl1", hashes == bfHashes}});
    std::fprintf(stderr, "sweep %s: %s=%s %-7s %.3f s  PSNR %.2f dB  SSIM %.4f  structured %.3f\n", study.name.c_str(),
                 set.knob.c_str(), set.value.c_str(), toString(m).c_str(), total, psnr, ssim, structured);
  }
}

}  // namespace

nlohmann::json runAccuracySweep(const LoadedStudy& loaded, const SweepOptions& opt) {
  const Study& study = loaded.study;
  const LoadedStudy memory = inMemory(loaded);
  glm::dvec3 lo, hi;
  worldBounds(memory.sequences, lo, hi);
  const Camera camera = fitCamera(study.camera, lo, hi, study.width, study.height);
  nlohmann::json out;
  out["study"] = study.name;
  out["width"] = study.width;
  out["height"] = study.height;
  out["frames"] = memory.frames();
  out["threads"] = resolveThreads(study.render.threads);
  out["machine"] = machineInfo();
  const std::vector<RgbImage> reference = renderReference(memory, camera, out);
  const std::vector<Method> methods =
      opt.methods.empty() ? std::vector<Method>(std::begin(kAllMethods), std::end(kAllMethods)) : opt.methods;
  out["points"] = nlohmann::json::array();
  for (const Setting& set : sweepSettings(study, opt)) sweepPoint(memory, set, methods, reference, lo, hi, opt, out["points"]);
  return out;
}

}  // namespace tvcast
