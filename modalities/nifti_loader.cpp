#include "nifti_loader.h"

#include <itkImage.h>
#include <itkImageFileReader.h>
#include <itkImageIOFactory.h>
#include <itkNiftiImageIO.h>
#include <itkNiftiImageIOFactory.h>
#include <unistd.h>

#include <cmath>
#include <cstring>
#include <fstream>
#include <limits>
#include <nlohmann/json.hpp>

#include "json_object.h"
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

// Frame timing from a BIDS sidecar next to the file (FrameTimesStart, FrameDuration), if any.
std::optional<std::vector<FrameTiming>> sidecarTiming(const fs::path& file, int frames) {
  std::string stem = file.filename().string();
  for (const char* ext : {".nii.gz", ".nii"})
    if (stem.size() > std::strlen(ext) && stem.compare(stem.size() - std::strlen(ext), std::strlen(ext), ext) == 0) {
      stem.resize(stem.size() - std::strlen(ext));
      break;
    }
  const fs::path sidecar = file.parent_path() / (stem + ".json");
  if (!fs::exists(sidecar)) return std::nullopt;
  std::ifstream in(sidecar);
  nlohmann::json j;
  try {
    j = nlohmann::json::parse(in);
  } catch (const nlohmann::json::parse_error& e) {
    fail(sidecar, std::string("not valid JSON: ") + e.what());
  }
  if (!j.is_object() || !j.contains("FrameTimesStart")) return std::nullopt;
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

VoxelType storageType(const NiftiHeader& h, double lo, double hi, bool integral) {
  if (h.uint8File && integral && lo >= 0 && hi <= 255) return VoxelType::UInt8;
  if (h.integerFile && integral && lo >= 0 && hi <= 65535) return VoxelType::UInt16;
  return VoxelType::Float32;
}

}  // namespace

std::size_t physicalMemory() {
  const long pages = sysconf(_SC_PHYS_PAGES), size = sysconf(_SC_PAGE_SIZE);
  return pages > 0 && size > 0 ? std::size_t(pages) * std::size_t(size) : std::size_t(1) << 34;
}

NiftiHeader readNiftiHeader(const fs::path& file) {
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

Sequence loadNifti(const fs::path& file, std::size_t memoryLimit) {
  const NiftiHeader h = readNiftiHeader(file);
  // Refuse absurd sizes before allocating: the float read buffer of every frame.
  const double bytes = double(h.dims.count()) * double(h.frames) * 4.0;
  if (h.dims.x < 1 || h.dims.y < 1 || h.dims.z < 1 || h.frames < 1 || bytes > double(memoryLimit))
    fail(file, "dims " + std::to_string(h.dims.x) + "x" + std::to_string(h.dims.y) + "x" + std::to_string(h.dims.z) +
                   "x" + std::to_string(h.frames) + " need " + std::to_string(bytes / 1e9) +
                   " GB, more than the memory limit of " + std::to_string(double(memoryLimit) / 1e9) + " GB");
  const double secondsPerUnit = checkNiftiData(file);
  using Image4 = itk::Image<float, 4>;
  auto reader = itk::ImageFileReader<Image4>::New();
  reader->SetImageIO(itk::NiftiImageIO::New());
  reader->SetFileName(file.string());
  try {
    reader->Update();
  } catch (const itk::ExceptionObject& e) {
    fail(file, std::string("cannot read the voxels (corrupt or truncated file?): ") + e.GetDescription());
  }
  const Image4* image = reader->GetOutput();
  const float* px = image->GetBufferPointer();
  const std::size_t perFrame = h.dims.count(), total = perFrame * std::size_t(h.frames);
  double lo = std::numeric_limits<double>::infinity(), hi = -lo;
  bool integral = true;
  for (std::size_t i = 0; i < total; ++i) {
    const float v = px[i];
    if (!std::isfinite(v)) fail(file, "voxel " + std::to_string(i % perFrame) + " of frame " + std::to_string(i / perFrame) +
                                          " is NaN or infinite after scaling: tvcast refuses such data");
    lo = std::min(lo, double(v));
    hi = std::max(hi, double(v));
    integral = integral && v == std::floor(v);
  }
  const VoxelType type = storageType(h, lo, hi, integral);
  std::vector<Volume> frames;
  frames.reserve(std::size_t(h.frames));
  for (int f = 0; f < h.frames; ++f) {
    Volume v(h.dims, type, h.worldFromIndex);
    const float* src = px + std::size_t(f) * perFrame;
    for (std::size_t i = 0; i < perFrame; ++i) v.set(i, src[i]);
    frames.push_back(std::move(v));
  }
  std::vector<FrameTiming> timing = uniformTiming(h.frames, h.timeStep_s * secondsPerUnit);
  if (auto t = sidecarTiming(file, h.frames)) timing = *t;
  Sequence s = Sequence::fromFrames(file.filename().string(), std::move(frames), timing);
  s.setValueRange({lo, hi});
  return s;
}

Sequence loadNiftiFrames(const std::vector<fs::path>& files, std::size_t memoryLimit) {
  if (files.empty()) throw InputError("a frame list needs at least one file");
  std::vector<Volume> frames;
  double lo = std::numeric_limits<double>::infinity(), hi = -lo;
  for (const auto& f : files) {
    Sequence one = loadNifti(f, memoryLimit);
    if (one.frameCount() != 1) fail(f, "a frame of a frame list must be 3D, this file has " + std::to_string(one.frameCount()) + " frames");
    Volume v = one.frame(0);
    if (!frames.empty() && !v.sameGeometry(frames.front(), 1e-4))
      fail(f, "dims or geometry differ from the first frame, " + files.front().string());
    lo = std::min(lo, one.valueRange().lo);
    hi = std::max(hi, one.valueRange().hi);
    frames.push_back(std::move(v));
  }
  // One storage type for all frames: the widest any frame needed.
  VoxelType widest = VoxelType::UInt8;
  for (const auto& v : frames)
    if (int(v.type()) > int(widest)) widest = v.type();
  for (auto& v : frames)
    if (v.type() != widest) {
      Volume w(v.dims(), widest, v.worldFromIndex());
      for (std::size_t i = 0; i < v.dims().count(); ++i) w.set(i, v.get(i));
      v = std::move(w);
    }
  Sequence s = Sequence::fromFrames(files.front().filename().string(), std::move(frames));
  s.setValueRange({lo, hi});
  return s;
}

}  // namespace tvcast
