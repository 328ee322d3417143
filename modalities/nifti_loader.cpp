#include "nifti_loader.h"

#include <itkImage.h>
#include <itkImageFileReader.h>
#include <itkImageIOFactory.h>
#include <itkNiftiImageIO.h>
#include <itkNiftiImageIOFactory.h>
#include <unistd.h>

#include <cmath>
#include <cstring>
#include <exception>
#include <functional>
#include <fstream>
#include <limits>
#include <memory>
#include <mutex>
#include <optional>
#include <nlohmann/json.hpp>

#include "core/json_object.h"
#include "core/memory.h"
#include "nifti2_reader.h"
#include "nifti_data_check.h"

namespace tvcast {

namespace fs = std::filesystem;

namespace {

[[noreturn]] void fail(const fs::path& file, const std::string& what) { throw InputError(file.string() + ": " + what); }

void registerNifti() {
  static const bool once = [] {
    itk::NiftiImageIOFactory::RegisterOneFactory();
    return true;
  }();
  (void)once;
}

itk::ImageIOBase::Pointer openHeader(const fs::path& file) {
  if (!fs::exists(file)) fail(file, "no such file");
  registerNifti();
  auto io = itk::NiftiImageIO::New();
  if (!io->CanReadFile(file.string().c_str())) fail(file, "not a readable NIfTI file (bad or truncated header)");
  io->SetFileName(file.string());
  try {
    io->ReadImageInformation();
  } catch (const itk::ExceptionObject& e) {
    fail(file, std::string("cannot read the NIfTI header: ") + e.GetDescription());
  }
  return io;
}

// What a BIDS sidecar next to the file says, if there is one: the frame timing (FrameTimesStart,
// FrameDuration) and the values' unit (Units).
struct Sidecar {
  std::optional<std::vector<FrameTiming>> timing;
  std::string units;
};

Sidecar readSidecar(const fs::path& file, int frames) {
  std::string stem = file.filename().string();
  for (const char* ext : {".nii.gz", ".nii"})
    if (stem.size() > std::strlen(ext) && stem.compare(stem.size() - std::strlen(ext), std::strlen(ext), ext) == 0) {
      stem.resize(stem.size() - std::strlen(ext));
      break;
    }
  const fs::path sidecar = file.parent_path() / (stem + ".json");
  Sidecar out;
  if (!fs::exists(sidecar)) return out;
  const nlohmann::json j = readJsonFile(sidecar, "the BIDS sidecar");
  if (!j.is_object()) return out;
  if (j.contains("Units")) {
    if (!j["Units"].is_string() || j["Units"].get<std::string>().empty() || j["Units"].get<std::string>().size() > 32)
      fail(sidecar, "/Units: expected the values' unit, a short string such as \"Bq/mL\"");
    out.units = j["Units"].get<std::string>();
  }
  out.timing = sidecarFrameTiming(sidecar, j, frames);
  return out;
}

}  // namespace

std::optional<std::vector<FrameTiming>> sidecarFrameTiming(const fs::path& sidecar, const nlohmann::json& j, int frames) {
  if (!j.contains("FrameTimesStart") && j.contains("RepetitionTime")) {  // BIDS BOLD: a volume every TR seconds
    const auto& tr = j["RepetitionTime"];
    if (!tr.is_number() || !(tr.get<double>() > 0) || !(tr.get<double>() < 1e5))
      fail(sidecar, "/RepetitionTime: expected seconds, > 0");
    return uniformTiming(frames, tr.get<double>());
  }
  if (!j.contains("FrameTimesStart")) return std::nullopt;
  auto numbers = [&](const char* key) {
    const auto& a = j.at(key);
    if (!a.is_array() || int(a.size()) != frames)
      fail(sidecar, std::string("/") + key + ": expected " + std::to_string(frames) + " numbers, one per frame");
    std::vector<double> v;
    for (const auto& x : a) {
      if (!x.is_number()) fail(sidecar, std::string("/") + key + ": expected numbers");
      v.push_back(x.get<double>());
    }
    return v;
  };
  const auto start = numbers("FrameTimesStart");
  if (!j.contains("FrameDuration")) fail(sidecar, "/FrameDuration: missing (BIDS-PET gives it with FrameTimesStart)");
  const auto dur = numbers("FrameDuration");
  std::vector<FrameTiming> t;
  for (int f = 0; f < frames; ++f) {
    if (!(dur[std::size_t(f)] > 0)) fail(sidecar, "/FrameDuration/" + std::to_string(f) + ": must be > 0");
    if (f > 0 && start[std::size_t(f)] < start[std::size_t(f - 1)])
      fail(sidecar, "/FrameTimesStart/" + std::to_string(f) + ": frames must start in order");
    t.push_back({start[std::size_t(f)], dur[std::size_t(f)]});
  }
  return t;
}

namespace {

// A NIfTI-2 file's header as readNiftiHeader describes one (Debian 12's ITK reads NIfTI-1 only).
NiftiHeader nifti2Header(const fs::path& file, const NiftiRawHeader& raw) {
  const std::int64_t nd = raw.dim[0];
  if (nd < 2 || nd > 4) fail(file, "dim[0] = " + std::to_string(nd) + ": tvcast reads 2D, 3D and 4D images");
  NiftiHeader h;
  std::int64_t n[4] = {1, 1, 1, 1};
  for (int a = 0; a < nd; ++a) n[a] = raw.dim[a + 1];
  for (int a = 0; a < 4; ++a)
    if (n[a] > 65535 * 16) fail(file, "dim[" + std::to_string(a + 1) + "] = " + std::to_string(n[a]) + " is larger than tvcast reads");
  h.dims = {int(n[0]), int(n[1]), int(n[2])};
  h.frames = int(n[3]);
  h.worldFromIndex = nifti2WorldFromIndex(raw);
  if (const std::string why = geometryProblem(h.worldFromIndex); !why.empty()) fail(file, "the header's geometry: " + why);
  if (nd == 4) h.timeStep_s = raw.pixdim[4] > 0 ? raw.pixdim[4] : 1.0;
  h.componentType = "NIfTI-2 datatype " + std::to_string(raw.datatype);
  h.uint8File = nifti2ByteType(raw);
  h.integerFile = nifti2IntegerType(raw);
  return h;
}

VoxelType storageType(const NiftiHeader& h, double lo, double hi, bool integral) {
  if (h.uint8File && integral && lo >= 0 && hi <= 255) return VoxelType::UInt8;
  if (h.integerFile && integral && lo >= 0 && hi <= 65535) return VoxelType::UInt16;
  return VoxelType::Float32;
}

}  // namespace

NiftiHeader readNiftiHeader(const fs::path& file) {
  // Before ITK, which would take a made-up geometry.
  const NiftiRawHeader raw = readNiftiRawHeader(file);
  if (raw.version == 2) return nifti2Header(file, raw);
  auto io = openHeader(file);
  const unsigned nd = io->GetNumberOfDimensions();
  if (nd < 2 || nd > 4) fail(file, "dim[0] = " + std::to_string(nd) + ": tvcast reads 2D, 3D and 4D images");
  if (io->GetNumberOfComponents() != 1)
    fail(file, std::to_string(io->GetNumberOfComponents()) + " components per voxel: tvcast reads scalar images");
  NiftiHeader h;
  int n[4] = {1, 1, 1, 1};
  for (unsigned a = 0; a < nd; ++a) n[a] = int(io->GetDimensions(a));
  h.dims = {n[0], n[1], n[2]};
  h.frames = n[3];
  glm::dvec3 spacing(1.0), origin(0.0);
  glm::dmat3 dir(1.0);
  for (unsigned a = 0; a < std::min(nd, 3u); ++a) {
    spacing[int(a)] = io->GetSpacing(a);
    origin[int(a)] = io->GetOrigin(a);
    const auto d = io->GetDirection(a);
    for (unsigned r = 0; r < std::min(nd, 3u); ++r) dir[int(a)][int(r)] = d[r];
  }
  for (int a = 0; a < 3; ++a) {
    if (!std::isfinite(spacing[a]) || !(spacing[a] > 0)) fail(file, "pixdim[" + std::to_string(a + 1) + "] is not a positive spacing");
    if (!std::isfinite(origin[a])) fail(file, "the origin (qoffset/srow) is not finite");
  }
  for (int c = 0; c < 3; ++c)
    for (int r = 0; r < 3; ++r)
      if (!std::isfinite(dir[c][r])) fail(file, "the direction matrix (qform/sform) is not finite");
  if (std::abs(glm::determinant(dir)) < 1e-6) fail(file, "the direction matrix (qform/sform) is singular");
  h.worldFromIndex = makeWorldFromIndex(spacing, origin, dir);
  if (const std::string why = geometryProblem(h.worldFromIndex); !why.empty()) fail(file, "the header's geometry: " + why);
  if (nd == 4) {
    h.timeStep_s = io->GetSpacing(3);
    if (!std::isfinite(h.timeStep_s) || !(h.timeStep_s > 0)) h.timeStep_s = 1.0;
  }
  const auto c = io->GetComponentType();
  h.componentType = itk::ImageIOBase::GetComponentTypeAsString(c);
  h.uint8File = c == itk::IOComponentEnum::UCHAR;
  h.integerFile = c != itk::IOComponentEnum::FLOAT && c != itk::IOComponentEnum::DOUBLE;
  return h;
}

namespace {

using Image4 = itk::Image<float, 4>;

// Frames [f0, f0 + n) of a NIfTI file as ITK reads them (floats, scl_slope/scl_inter applied),
// frame after frame, x fastest. ITK's NIfTI reader reads only the requested region: a seek in a
// .nii, a decompression up to the region's end in a .nii.gz.
struct FramesRead {
  Image4::Pointer image;     // owns the voxels (NIfTI-1, through ITK)
  std::vector<float> own;    // or these (NIfTI-2, read by tvcast)
  const float* px = nullptr;  // the first frame asked for
};
FramesRead readFrames(const fs::path& file, int f0, int n) {
  const std::string which = "frames " + std::to_string(f0) + " to " + std::to_string(f0 + n - 1);
  NiftiRawHeader raw;
  try {
    raw = readNiftiRawHeader(file);
  } catch (const InputError& e) {
    fail(file, "cannot read the voxels of " + which + " (the file changed or went away?): " + e.what());
  }
  if (raw.version == 2) {
    FramesRead r;
    r.own = readNifti2Frames(file, raw, f0, n);
    r.px = r.own.data();
    return r;
  }
  auto reader = itk::ImageFileReader<Image4>::New();
  reader->SetImageIO(itk::NiftiImageIO::New());
  reader->SetFileName(file.string());
  Image4::RegionType wanted;
  try {
    reader->UpdateOutputInformation();
    wanted = reader->GetOutput()->GetLargestPossibleRegion();
    wanted.SetIndex(3, f0);
    wanted.SetSize(3, std::size_t(n));
    reader->GetOutput()->SetRequestedRegion(wanted);
    reader->Update();
  } catch (const itk::ExceptionObject& e) {
    fail(file, "cannot read the voxels of frames " + std::to_string(f0) + " to " + std::to_string(f0 + n - 1) +
                   " (corrupt or truncated file?): " + e.GetDescription());
  }
  Image4::Pointer image = reader->GetOutput();
  if (!image->GetBufferedRegion().IsInside(wanted)) fail(file, "the reader did not return the frames asked for");
  return {image, {}, image->GetBufferPointer() + image->ComputeOffset(wanted.GetIndex())};
}

// Min, max and whether all values are integers over frames starting at frame f0; refuses NaN
// and infinities naming the voxel and frame.
struct ValueScan {
  double lo = std::numeric_limits<double>::infinity(), hi = -std::numeric_limits<double>::infinity();
  bool integral = true;
  void add(const fs::path& file, const float* px, std::size_t perFrame, int f0, int frames) {
    const std::size_t total = perFrame * std::size_t(frames);
    for (std::size_t i = 0; i < total; ++i) {
      const float v = px[i];
      if (!std::isfinite(v))
        fail(file, "voxel " + std::to_string(i % perFrame) + " of frame " + std::to_string(f0 + int(i / perFrame)) +
                       " is NaN or infinite after scaling: tvcast refuses such data");
      lo = std::min(lo, double(v));
      hi = std::max(hi, double(v));
      integral = integral && v == std::floor(v);
    }
  }
};

Volume toVolume(const NiftiHeader& h, VoxelType type, const float* src) {
  Volume v(h.dims, type, h.worldFromIndex);
  for (std::size_t i = 0; i < h.dims.count(); ++i) v.set(i, src[i]);
  return v;
}

// The frames of a streamed 4D file (those of its window, first..last): at most one chunk of
// consecutive frames, converted, kept.
struct FrameChunks {
  fs::path file;
  NiftiHeader header;
  VoxelType type;
  int chunkFrames = 1;
  int last = 0;  // the window's last frame: no chunk reads past it
  std::mutex mutex;
  int first = 0;
  std::vector<Volume> chunk;

  Volume frame(int f) {
    std::lock_guard<std::mutex> lock(mutex);
    if (f < first || f >= first + int(chunk.size())) {
      chunk.clear();  // the old chunk goes before the new one is read
      const int n = std::min(chunkFrames, last + 1 - f);
      const FramesRead r = readFrames(file, f, n);
      for (int i = 0; i < n; ++i) chunk.push_back(toVolume(header, type, r.px + std::size_t(i) * header.dims.count()));
      first = f;
    }
    return chunk[std::size_t(f - first)];
  }
};

// The frames first..last of a file that a process keeps (all of them unless a window is given),
// and the hull lo..hi of those and the frames whose values it summarizes.
struct Window {
  int first = 0, last = -1;
  int lo = 0, hi = -1;
  int count() const { return std::max(0, last - first + 1); }
  bool whole(int frames) const { return first == 0 && last == frames - 1; }
  [[noreturn]] void refuse(const fs::path& file, int f) const {
    fail(file, "frame " + std::to_string(f) + " is not among the frames this process reads (" + std::to_string(first) +
                   ".." + std::to_string(last) + ")");
  }
};

// Of `frames` frames, those a process keeps and reads.
Window windowOf(int frames, const FrameWindow* window) {
  if (!window || frames == 1) return {0, frames - 1, 0, frames - 1};
  const WindowFrames f = window->framesOf(frames);
  Window w{std::max(f.first, 0), std::min(f.last, frames - 1), 0, -1};
  const int s0 = std::max(f.scanFirst, 0), s1 = std::min(f.scanLast, frames - 1);
  if (w.count()) w.lo = w.first, w.hi = w.last;
  if (s0 <= s1) w.lo = w.count() ? std::min(w.lo, s0) : s0, w.hi = w.count() ? std::max(w.hi, s1) : s1;
  return w;
}

// The kept frames read (held, a single read) or scanned (streamed, in chunks of `chunkFrames`),
// and the hull's other frames scanned in chunks.
FramesRead readWindow(const fs::path& file, const Window& w, bool streamed, int chunkFrames, std::size_t perFrame,
                      ValueScan& scan) {
  auto scanFrames = [&](int a, int b) {
    for (int f = a; f <= b; f += chunkFrames) {
      const int n = std::min(chunkFrames, b + 1 - f);
      scan.add(file, readFrames(file, f, n).px, perFrame, f, n);
    }
  };
  if (w.count() == 0) {
    scanFrames(w.lo, w.hi);
    return {};
  }
  scanFrames(w.lo, w.first - 1);
  scanFrames(w.last + 1, w.hi);
  if (streamed) {
    scanFrames(w.first, w.last);
    return {};
  }
  FramesRead r = readFrames(file, w.first, w.count());
  scan.add(file, r.px, perFrame, w.first, w.count());
  return r;
}

// What every process's window holds (window->combine), called even when this process's read
// failed, whose error then goes on.
void combineScans(const FrameWindow& window, const std::function<void()>& read, ValueScan& scan, int* widestType = nullptr) {
  ValueSummary mine;
  std::exception_ptr error;
  try {
    read();
    mine = {scan.lo, scan.hi, scan.integral, false, widestType ? *widestType : 0};
  } catch (...) {
    error = std::current_exception();
    mine.failed = true;
  }
  const ValueSummary all = window.combine(mine);
  if (error) std::rethrow_exception(error);
  scan.lo = all.lo, scan.hi = all.hi, scan.integral = all.integral;
  if (widestType) *widestType = all.widestType;
}

}  // namespace

Sequence loadNifti(const fs::path& file, std::size_t memoryLimit, std::size_t holdBytes, const FrameWindow* window) {
  const NiftiHeader h = readNiftiHeader(file);
  const bool windowed = window && h.frames > 1;
  const Window w = windowOf(h.frames, window);
  // Refuse absurd sizes before allocating: the float read buffer of the window's frames, or of
  // one frame when they are streamed (in the read, as windows differ: every process then still
  // takes part in the combine).
  const double frameBytes = double(h.dims.count()) * 4.0, bytes = frameBytes * double(w.count());
  const bool streamed = w.count() > 1 && bytes > double(holdBytes);
  const double need = streamed ? frameBytes : bytes;
  auto checkSize = [&](bool memory) {
    if (h.dims.x < 1 || h.dims.y < 1 || h.dims.z < 1 || h.frames < 1 || (memory && need > double(memoryLimit)))
      fail(file, "dims " + std::to_string(h.dims.x) + "x" + std::to_string(h.dims.y) + "x" + std::to_string(h.dims.z) +
                     "x" + std::to_string(h.frames) + " need " + std::to_string(need / 1e9) +
                     " GB, more than the memory limit of " + std::to_string(double(memoryLimit) / 1e9) + " GB");
  };
  checkSize(!windowed);
  const Sidecar sidecar = readSidecar(file, h.frames);
  const std::size_t perFrame = h.dims.count();
  const int chunkFrames = int(std::clamp(double(holdBytes) / frameBytes, 1.0, double(h.frames)));
  // 1. The window's voxel data checked (a window of no frames: only the header's time unit), its
  // frames read and their values scanned (streamed: a first pass; the frames are read again, a
  // chunk at a time, when asked for); 2. the voxel type from every process's values.
  ValueScan scan;
  FramesRead held;
  double secondsPerUnit = 1.0;
  auto read = [&] {
    checkSize(true);
    secondsPerUnit = checkNiftiData(file, w.lo <= w.hi ? w.lo : 0, w.lo <= w.hi ? w.hi : -1);
    held = readWindow(file, w, streamed, chunkFrames, perFrame, scan);
  };
  if (windowed) combineScans(*window, read, scan);
  else read();
  std::vector<FrameTiming> timing = uniformTiming(h.frames, h.timeStep_s * secondsPerUnit);
  if (sidecar.timing) timing = *sidecar.timing;
  const VoxelType type = storageType(h, scan.lo, scan.hi, scan.integral);
  std::optional<Sequence> s;
  if (streamed) {
    auto chunks = std::make_shared<FrameChunks>();
    chunks->file = file;
    chunks->header = h;
    chunks->type = type;
    chunks->chunkFrames = chunkFrames;
    chunks->last = w.last;
    s.emplace(file.filename().string(), GridLayout{h.dims, type, h.worldFromIndex}, timing, [chunks, w, file](int f) {
      if (f < w.first || f > w.last) w.refuse(file, f);
      return chunks->frame(f);
    });
  } else {
    std::vector<Volume> frames;
    frames.reserve(std::size_t(w.count()));
    for (int i = 0; i < w.count(); ++i) frames.push_back(toVolume(h, type, held.px + std::size_t(i) * perFrame));
    if (w.whole(h.frames)) {
      s = Sequence::fromFrames(file.filename().string(), std::move(frames), timing);
    } else {
      auto mine = std::make_shared<const std::vector<Volume>>(std::move(frames));
      s.emplace(file.filename().string(), GridLayout{h.dims, type, h.worldFromIndex}, timing, [mine, w, file](int f) {
        if (f < w.first || f > w.last) w.refuse(file, f);
        return (*mine)[std::size_t(f - w.first)];
      });
    }
  }
  s->setValueRange({scan.lo, scan.hi});
  s->setUnits(sidecar.units);
  return *std::move(s);
}

Sequence loadNiftiFrames(const std::vector<fs::path>& files, std::size_t memoryLimit, std::size_t holdBytes,
                         const FrameWindow* window) {
  if (files.empty()) throw InputError("a frame list needs at least one file");
  const int count = int(files.size());
  const Window w = windowOf(count, window);
  // One pass over the window's files, one at a time: geometry (against the first file's header),
  // value range and the widest storage type; the kept frames held while they fit.
  const NiftiHeader first = readNiftiHeader(files.front());
  ValueScan scan;
  int widest = int(VoxelType::UInt8);
  double bytes = 0;
  std::vector<Volume> frames;
  auto read = [&] {
    for (int f = w.lo; f <= w.hi; ++f) {
      const fs::path& file = files[std::size_t(f)];
      Sequence one = loadNifti(file, memoryLimit, holdBytes);
      if (one.frameCount() != 1) fail(file, "a frame of a frame list must be 3D, this file has " + std::to_string(one.frameCount()) + " frames");
      Volume v = one.frame(0);
      if (!(v.dims() == first.dims) || !Volume::samePlacement(v.worldFromIndex(), first.worldFromIndex, 1e-4))
        fail(file, "dims or geometry differ from the first frame, " + files.front().string());
      scan.lo = std::min(scan.lo, one.valueRange().lo);
      scan.hi = std::max(scan.hi, one.valueRange().hi);
      widest = std::max(widest, int(v.type()));
      if (f < w.first || f > w.last) continue;
      bytes += double(v.dims().count()) * 4.0;
      frames.push_back(std::move(v));
      // Past the hold limit the frames are not kept: they are read again, one file at a time.
      if (bytes > double(holdBytes)) frames.clear();
    }
  };
  if (window && count > 1) combineScans(*window, read, scan, &widest);
  else read();
  const VoxelType type = VoxelType(widest);
  auto widen = [type](Volume v) {
    if (v.type() == type) return v;
    Volume wide(v.dims(), type, v.worldFromIndex());
    for (std::size_t i = 0; i < v.dims().count(); ++i) wide.set(i, v.get(i));
    return wide;
  };
  std::optional<Sequence> s;
  if (bytes <= double(holdBytes) && w.whole(count)) {
    for (auto& v : frames) v = widen(std::move(v));
    s = Sequence::fromFrames(files.front().filename().string(), std::move(frames));
  } else {
    const bool held = bytes <= double(holdBytes);
    auto mine = std::make_shared<std::vector<Volume>>();
    if (held)
      for (auto& v : frames) mine->push_back(widen(std::move(v)));
    const GridLayout layout{first.dims, type, first.worldFromIndex};
    s.emplace(files.front().filename().string(), layout, uniformTiming(count),
              [files, memoryLimit, holdBytes, widen, w, held, mine](int f) {
                if (f < w.first || f > w.last) w.refuse(files[std::size_t(f)], f);
                if (held) return (*mine)[std::size_t(f - w.first)];
                return widen(loadNifti(files[std::size_t(f)], memoryLimit, holdBytes).frame(0));
              });
  }
  s->setValueRange({scan.lo, scan.hi});
  return *std::move(s);
}

}  // namespace tvcast
