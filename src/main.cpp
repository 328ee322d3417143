// tvcast: ray-casting time-varying multimodal volumes with frame-to-frame coherence.
#include <unistd.h>

#include <cstdio>
#include <cstring>
#include <fstream>
#include <sstream>
#include <exception>
#include <iostream>
#include <optional>
#include <string>
#include <vector>

#include "animation.h"
#include "accuracy_sweep.h"
#include "bench.h"
#include "block_store.h"
#include "ooc_bench.h"
#include "ooc_study.h"
#include "trl.h"
#include "json_object.h"
#include "memory_tuning.h"
#include "modality_presets.h"
#include "dicom_loader.h"
#include "nifti_loader.h"
#include "rigid_registration.h"
#include "study_export.h"
#include "study_loader.h"
#include "transform_io.h"
#include "tracer_simulator.h"
#include "source_loader.h"
#include "study.h"

namespace {

using namespace tvcast;

const char* kUsage = R"(tvcast — ray-casting time-varying multimodal volumes with frame-to-frame coherence

usage:
  tvcast render STUDY.json [options]   render the study's animation
  tvcast info STUDY.json | FILE.nii[.gz] [FILE ...] | DICOM_FOLDER | FILE.dcm
                                       geometry, frames with times, value range, TRL (the paper's Table 1)
  tvcast bench STUDY.json [--methods all|M,M,...] [--repeat N] [--json FILE] [--size WxH] [--threads N]
                         [--sweep [--quick]] [--memory-budget SIZE] [--store DIR]
                                       run the methods in one process and print the paper's Table 2
  tvcast simulate spect|pet --out FILE.nii.gz [--atlas AAL.nii.gz] [--labels AAL.txt] [--frames N]
                [--size N] [--spacing MM] [--fwhm MM] [--noise] [--seed N]
                                       write a SIMULATED dynamic brain SPECT/PET (4D NIfTI + BIDS sidecar)
  tvcast register --fixed F --moving M -o T.tfm [--affine] [--levels N]
                                       rigid (or affine) Mattes-MI registration of M onto F (NIfTI or
                                       DICOM; 4D: the first frame); writes an ITK transform file
  tvcast store STUDY.json [--memory-budget SIZE] [--store DIR]
                                       open or build the study's out-of-core block store
  tvcast export STUDY.json --out DIR [--size WxH]     the frames, transfer functions and camera, for
                                                      a peer renderer (bench/peers)
  tvcast --help | --version

render options:
  --method M        bf-sl1 | bf-sl2 | coh-sl1 | coh-sl2 | coh-sl3 | simul
                    (default: the study's render.method)
  --out DIR         output folder (default: the study's output.dir, else out/<study name>)
  --size WxH        image size in pixels (default: the study's, else 800x800)
  --frames A:B      render frames A..B, inclusive, 0-based (default: all)
  --threads N       worker threads, 0 = all cores (default: the study's, else 0)
  --float           also write float frames (EXR) for accuracy work
  --stats FILE      write per-frame statistics as JSON
  --memory-budget SIZE
                    render out of core from the study's block store (built on first use) within
                    SIZE bytes (e.g. 512M, 2G; also the study's out_of_core.memory_budget)
  --store DIR       the block store's folder (default: the study's out_of_core.store, else
                    out/<study name>/store)
  --no-gif          do not write animation.gif

outputs: DIR/frame_0000.png ... and DIR/animation.gif; written together, or not at all.
)";

struct UsageError : std::runtime_error {
  using std::runtime_error::runtime_error;
};

int parseInt(const std::string& flag, const std::string& s) {
  try {
    std::size_t used = 0;
    const long v = std::stol(s, &used);
    if (used != s.size() || v < INT32_MIN || v > INT32_MAX) throw std::invalid_argument(s);
    return int(v);
  } catch (const std::exception&) {
    throw UsageError(flag + ": expected an integer, got '" + s + "'");
  }
}

using StudyData = LoadedStudy;

// Loads every modality before anything is written.
StudyData loadStudyData(const Study& study) { return loadStudy(study); }

void parseSize(const std::string& size, Study& study) {
  const auto x = size.find('x');
  if (x == std::string::npos) throw UsageError("--size: expected WxH, got '" + size + "'");
  study.width = parseInt("--size", size.substr(0, x));
  study.height = parseInt("--size", size.substr(x + 1));
  if (study.width < 1 || study.height < 1 || study.width > kMaxImageSide || study.height > kMaxImageSide)
    throw UsageError("--size: each side must be in [1, " + std::to_string(kMaxImageSide) + "]");
}

void parseThreads(const std::string& threads, Study& study) {
  study.render.threads = parseInt("--threads", threads);
  if (study.render.threads < 0 || study.render.threads > 1024) throw UsageError("--threads: expected 0..1024");
}

bool isNifti(const std::string& p) {
  auto ends = [&](const std::string& e) { return p.size() > e.size() && p.compare(p.size() - e.size(), e.size(), e) == 0; };
  return ends(".nii") || ends(".nii.gz");
}

bool isDicom(const std::string& p) {
  return std::filesystem::is_directory(p) || (p.size() > 4 && p.compare(p.size() - 4, 4, ".dcm") == 0);
}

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

int info(const std::vector<std::string>& args) {
  if (args.empty()) throw UsageError("info: expected a study file, or NIfTI files");
  const bool data = isNifti(args[0]) || isDicom(args[0]);
  if (!data && args.size() != 1) throw UsageError("info: expected one study file");
  const StudyData d = loadStudyData(data ? dataStudy(args) : Study::load(args[0]));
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
    if (d.regions[i]) {
      inside = voxelsInside(*d.regions[i], s.layout());
      std::size_t n = 0;
      for (auto v : inside) n += v;
      std::printf("  region: %zu of %zu voxels inside (%.1f%%); the others are empty\n", n, inside.size(),
                  100.0 * double(n) / double(inside.size()));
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
    std::printf("  decoded against raw frames (empty voxels' changes are not coded): max %g, RMS %g\n",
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

// --store DIR: the block store's folder (out of core).
void setStore(Study& study, const std::string& dir) {
  if (!study.outOfCore) study.outOfCore = OutOfCoreSpec{};
  study.outOfCore->store = std::filesystem::path(dir);
}

std::size_t parseBudget(const std::string& text) {
  try {
    return parseByteSize(text, "--memory-budget");
  } catch (const std::invalid_argument& e) {
    throw UsageError(e.what());
  }
}

// --memory-budget (0 when absent). The budget given on the command line also bounds what the
// loaders keep of the sources: it becomes the study's out-of-core budget.
std::size_t applyBudget(Study& study, const std::optional<std::string>& text) {
  if (!text) return 0;
  const std::size_t budget = parseBudget(*text);
  if (budget > 0) {
    if (!study.outOfCore) study.outOfCore = OutOfCoreSpec{};
    study.outOfCore->memoryBudget = budget;
  }
  return budget;
}

int bench(const std::vector<std::string>& args) {
  std::optional<std::string> studyPath, methods, json, size, threads, budget, storeDir;
  int repeat = 1;
  bool sweep = false, quick = false;
  for (std::size_t i = 0; i < args.size(); ++i) {
    const std::string& a = args[i];
    auto value = [&](std::optional<std::string>& dst) {
      if (i + 1 >= args.size()) throw UsageError(a + ": missing value");
      dst = args[++i];
    };
    if (a == "--methods") value(methods);
    else if (a == "--memory-budget") value(budget);
    else if (a == "--store") value(storeDir);
    else if (a == "--sweep") sweep = true;
    else if (a == "--quick") quick = true;
    else if (a == "--json") value(json);
    else if (a == "--size") value(size);
    else if (a == "--threads") value(threads);
    else if (a == "--repeat") {
      std::optional<std::string> r;
      value(r);
      repeat = parseInt("--repeat", *r);
      if (repeat < 1 || repeat > 100) throw UsageError("--repeat: expected 1..100");
    } else if (!a.empty() && a[0] == '-') throw UsageError("unknown option " + a);
    else if (studyPath) throw UsageError("more than one study given");
    else studyPath = a;
  }
  if (!studyPath) throw UsageError("bench: no study file given");
  Study study = Study::load(*studyPath);
  if (size) parseSize(*size, study);
  if (threads) parseThreads(*threads, study);
  BenchOptions opt;
  opt.repeat = repeat;
  if (!methods || *methods == "all") {
    opt.methods.assign(std::begin(kAllMethods), std::end(kAllMethods));
  } else {
    std::stringstream ss(*methods);
    std::string m;
    while (std::getline(ss, m, ',')) {
      Method parsed;
      if (!parseMethod(m, parsed)) throw UsageError("--methods: unknown method '" + m + "'");
      opt.methods.push_back(parsed);
    }
  }
  const std::size_t memoryBudget = applyBudget(study, budget);
  if (storeDir) setStore(study, *storeDir);
  const StudyData d = loadStudyData(study);
  nlohmann::json result;
  if (!sweep && (memoryBudget > 0 || study.outOfCore)) {
    const OutOfCoreBenchResult r = runOutOfCoreBench(d, opt, memoryBudget);
    std::fputs(r.table().c_str(), stdout);
    result = r.toJson();
  } else if (sweep) {
    SweepOptions so;
    so.quick = quick;
    if (methods && *methods != "all") so.methods = opt.methods;
    result = runAccuracySweep(d, so);
  } else {
    const BenchResult r = runBench(d, opt);
    std::fputs(r.table().c_str(), stdout);
    result = r.toJson();
  }
  const std::filesystem::path out = json ? std::filesystem::path(*json)
                                         : std::filesystem::path("out") / study.name / (sweep ? "sweep.json" : "bench.json");
  if (out.has_parent_path()) std::filesystem::create_directories(out.parent_path());
  const auto tmp = std::filesystem::path(out.string() + ".partial");
  {
    std::ofstream f(tmp);
    f << result.dump(2) << "\n";
    if (!f) throw std::runtime_error(out.string() + ": cannot write the benchmark JSON");
  }
  std::filesystem::rename(tmp, out);
  std::printf("wrote %s\n", out.string().c_str());
  const char* list = sweep ? "points" : "methods";
  for (const auto& m : result[list])
    if (!m["identical_to_bf_sl1"].get<bool>()) {
      std::fprintf(stderr, "tvcast: error: %s frames differ from BF-SL1's\n", m["method"].get<std::string>().c_str());
      return 1;
    }
  return 0;
}

Sequence loadImage(const std::string& path) {
  const std::size_t limit = physicalMemory() / 10 * 8;
  if (isDicom(path)) return loadDicom(path, "", limit);
  if (isNifti(path)) return loadNifti(path, limit);
  throw UsageError(path + ": expected a NIfTI file (.nii, .nii.gz), a DICOM file (.dcm) or a DICOM folder");
}

int exportCommand(const std::vector<std::string>& args) {
  std::optional<std::string> studyPath, out, size;
  for (std::size_t i = 0; i < args.size(); ++i) {
    const std::string& a = args[i];
    auto value = [&](std::optional<std::string>& dst) {
      if (i + 1 >= args.size()) throw UsageError(a + ": missing value");
      dst = args[++i];
    };
    if (a == "--out") value(out);
    else if (a == "--size") value(size);
    else if (!a.empty() && a[0] == '-') throw UsageError("export: unknown option " + a);
    else if (studyPath) throw UsageError("export: more than one study given");
    else studyPath = a;
  }
  if (!studyPath || !out) throw UsageError("export: a study and --out DIR are required");
  Study study = Study::load(*studyPath);
  if (size) parseSize(*size, study);
  exportStudy(loadStudyData(study), *out);
  std::printf("exported %s to %s\n", study.name.c_str(), out->c_str());
  return 0;
}

int registerCommand(const std::vector<std::string>& args) {
  std::optional<std::string> fixed, moving, out;
  RegistrationOptions o;
  for (std::size_t i = 0; i < args.size(); ++i) {
    const std::string& a = args[i];
    auto value = [&]() -> std::string {
      if (i + 1 >= args.size()) throw UsageError(a + ": missing value");
      return args[++i];
    };
    if (a == "--fixed") fixed = value();
    else if (a == "--moving") moving = value();
    else if (a == "-o" || a == "--out") out = value();
    else if (a == "--affine") o.affine = true;
    else if (a == "--levels") {
      o.levels = parseInt("--levels", value());
      if (o.levels < 1 || o.levels > 3) throw UsageError("--levels: expected 1..3");
    } else throw UsageError("register: unknown option " + a);
  }
  if (!fixed || !moving || !out) throw UsageError("register: --fixed, --moving and -o are required");
  const Sequence f = loadImage(*fixed), m = loadImage(*moving);
  const RegistrationResult r = registerVolumes(f.frame(0), m.frame(0), o);
  writeTransformFile(*out, r.fixedToMoving);
  std::printf("%s registration: Mattes MI %.4f -> %.4f (lower is better), %d iterations; wrote %s\n",
              o.affine ? "affine" : "rigid", r.metricBefore, r.metricAfter, r.iterations, out->c_str());
  return 0;
}

int simulate(const std::vector<std::string>& args) {
  if (args.empty() || (args[0] != "spect" && args[0] != "pet")) throw UsageError("simulate: expected spect or pet");
  TracerSimulation sim;
  sim.kind = args[0] == "spect" ? TracerSimulation::Kind::SPECT : TracerSimulation::Kind::PET;
  std::string atlas = "/usr/share/mricron/templates/aal.nii.gz", labels = "/usr/share/mricron/templates/aal.nii.txt";
  std::optional<std::string> out;
  for (std::size_t i = 1; i < args.size(); ++i) {
    const std::string& a = args[i];
    auto value = [&]() -> std::string {
      if (i + 1 >= args.size()) throw UsageError(a + ": missing value");
      return args[++i];
    };
    auto number = [&](double lo, double hi) {
      const std::string v = value();
      try {
        std::size_t used = 0;
        const double x = std::stod(v, &used);
        if (used != v.size() || !(x >= lo && x <= hi)) throw std::invalid_argument(v);
        return x;
      } catch (const std::exception&) {
        throw UsageError(a + ": expected a number in [" + std::to_string(lo) + ", " + std::to_string(hi) + "], got '" + v + "'");
      }
    };
    if (a == "--out") out = value();
    else if (a == "--atlas") atlas = value();
    else if (a == "--labels") labels = value();
    else if (a == "--frames") sim.frames = int(number(1, 1000));
    else if (a == "--size") sim.size = int(number(2, 512));
    else if (a == "--spacing") sim.spacing_mm = number(0.1, 50);
    else if (a == "--fwhm") sim.fwhm_mm = number(0.1, 100);
    else if (a == "--seed") sim.seed = std::uint32_t(number(0, 4294967295.0));
    else if (a == "--noise") sim.noise = true;
    else throw UsageError("simulate: unknown option " + a);
  }
  if (!out) throw UsageError("simulate: --out FILE.nii.gz is required");
  const Sequence atlasSeq = loadNifti(atlas, physicalMemory() / 10 * 8);
  writeSimulation(*out, sim, atlasSeq.frame(0), AtlasLabels::read(labels));
  std::printf("wrote %s (simulated %s, %d frames, %d^3 at %.2f mm) and its BIDS sidecar\n", out->c_str(),
              args[0].c_str(), sim.frames, sim.size, sim.spacing_mm);
  return 0;
}

int render(const std::vector<std::string>& args) {
  std::optional<std::string> studyPath;
  Study study;
  std::optional<std::string> method, out, size, frames, threads, stats, budget, storeDir;
  bool floatFrames = false, noGif = false;
  for (std::size_t i = 0; i < args.size(); ++i) {
    const std::string& a = args[i];
    auto value = [&](std::optional<std::string>& dst) {
      if (i + 1 >= args.size()) throw UsageError(a + ": missing value");
      dst = args[++i];
    };
    if (a == "--method") value(method);
    else if (a == "--out") value(out);
    else if (a == "--size") value(size);
    else if (a == "--frames") value(frames);
    else if (a == "--threads") value(threads);
    else if (a == "--stats") value(stats);
    else if (a == "--memory-budget") value(budget);
    else if (a == "--store") value(storeDir);
    else if (a == "--float") floatFrames = true;
    else if (a == "--no-gif") noGif = true;
    else if (!a.empty() && a[0] == '-') throw UsageError("unknown option " + a);
    else if (studyPath) throw UsageError("more than one study given: " + *studyPath + ", " + a);
    else studyPath = a;
  }
  if (!studyPath) throw UsageError("render: no study file given");
  study = Study::load(*studyPath);

  if (method && !parseMethod(*method, study.render.method))
    throw UsageError("--method: unknown method '" + *method + "' (bf-sl1, bf-sl2, coh-sl1, coh-sl2, coh-sl3, simul)");
  if (size) parseSize(*size, study);
  if (threads) parseThreads(*threads, study);
  if (noGif) study.output.gif = false;
  AnimationOptions opt;
  if (frames) {
    const auto c = frames->find(':');
    if (c == std::string::npos) throw UsageError("--frames: expected A:B, got '" + *frames + "'");
    opt.firstFrame = parseInt("--frames", frames->substr(0, c));
    opt.lastFrame = parseInt("--frames", frames->substr(c + 1));
    if (opt.firstFrame < 0 || opt.lastFrame < opt.firstFrame) throw UsageError("--frames: expected 0 <= A <= B");
  }
  opt.floatFrames = floatFrames || study.output.floatFrames;
  if (stats) opt.statsFile = *stats;
  opt.outDir = out ? std::filesystem::path(*out)
                   : study.output.dir ? study.resolve(*study.output.dir) : std::filesystem::path("out") / study.name;
  opt.progress = ::isatty(2);
  opt.memoryBudget = applyBudget(study, budget);
  if (storeDir) setStore(study, *storeDir);

  const StudyData d = loadStudyData(study);
  const AnimationResult r = renderAnimation(d, opt);
  double total = r.preprocessSeconds;
  for (const auto& f : r.frames) total += f.seconds;
  std::printf("%s: %zu frames with %s%s in %.3f s (pre-processing %.3f s) -> %s\n", study.name.c_str(), r.frames.size(),
              toString(study.render.method).c_str(), r.outOfCore ? " out of core" : "", total, r.preprocessSeconds,
              opt.outDir.string().c_str());
  return 0;
}

// tvcast store STUDY [--memory-budget SIZE]: opens the study's block store, or builds it by
// streaming the frames, and prints its blocks.
int storeCommand(const std::vector<std::string>& args) {
  std::optional<std::string> studyPath, budget, storeDir;
  for (std::size_t i = 0; i < args.size(); ++i) {
    const std::string& a = args[i];
    if (a == "--memory-budget" || a == "--store") {
      if (i + 1 >= args.size()) throw UsageError(a + ": missing value");
      (a == "--store" ? storeDir : budget) = args[++i];
    } else if (!a.empty() && a[0] == '-') throw UsageError("unknown option " + a);
    else if (studyPath) throw UsageError("more than one study given");
    else studyPath = a;
  }
  if (!studyPath) throw UsageError("store: no study file given");
  Study study = Study::load(*studyPath);
  const std::size_t memoryBudget = applyBudget(study, budget);
  if (storeDir) setStore(study, *storeDir);
  const StudyData d = loadStudyData(study);
  const OutOfCorePlan plan = planOutOfCore(d, memoryBudget);
  const auto store = openOrBuildStore(d, plan, &std::cout);
  for (const auto& m : store->modalities()) {
    std::size_t blocks = 0, smallest = SIZE_MAX, largest = 0;
    std::uint64_t bytes = 0;
    for (const auto& s : m.spans)
      for (const auto& b : s.blocks) {
        ++blocks;
        bytes += b.bytes;
        const glm::ivec3 e = b.hi - b.lo;
        const std::size_t cells = std::size_t(e.x) * std::size_t(e.y) * std::size_t(e.z);
        smallest = std::min(smallest, cells);
        largest = std::max(largest, cells);
      }
    std::printf("  %s: %dx%dx%d, %d frames in %zu span(s), %zu blocks of %zu to %zu cells, %.1f MiB on disk\n",
                m.name.c_str(), m.layout.dims.x, m.layout.dims.y, m.layout.dims.z, m.frames, m.spans.size(), blocks,
                smallest, largest, double(bytes) / (1 << 20));
  }
  std::printf("peak RSS %.1f MiB\n", double(peakRssBytes()) / (1 << 20));
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  tuneAllocator();
  std::vector<std::string> args(argv + 1, argv + argc);
  try {
    if (args.empty() || args[0] == "--help" || args[0] == "-h" || args[0] == "help") {
      std::fputs(kUsage, args.empty() ? stderr : stdout);
      return args.empty() ? 2 : 0;
    }
    if (args[0] == "--version") {
      std::printf("tvcast %s\n", TVCAST_VERSION);
      return 0;
    }
    if (args[0] == "render") return render({args.begin() + 1, args.end()});
    if (args[0] == "info") return info({args.begin() + 1, args.end()});
    if (args[0] == "bench") return bench({args.begin() + 1, args.end()});
    if (args[0] == "export") return exportCommand({args.begin() + 1, args.end()});
    if (args[0] == "store") return storeCommand({args.begin() + 1, args.end()});
    if (args[0] == "simulate") return simulate({args.begin() + 1, args.end()});
    if (args[0] == "register") return registerCommand({args.begin() + 1, args.end()});
    throw UsageError("unknown command '" + args[0] + "' (see tvcast --help)");
  } catch (const UsageError& e) {
    std::fprintf(stderr, "tvcast: %s\n", e.what());
    return 2;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "tvcast: error: %s\n", e.what());
    return 1;
  }
}
