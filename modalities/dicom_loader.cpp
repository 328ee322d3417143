#include "dicom_loader.h"

#include <gdcmImageReader.h>
#include <gdcmTrace.h>
#include <gdcmUIDGenerator.h>
#include <itkGDCMImageIO.h>
#include <itkGDCMImageIOFactory.h>
#include <itkGDCMSeriesFileNames.h>
#include <itkImage.h>
#include <itkImageFileReader.h>
#include <itkImageFileWriter.h>
#include <itkImageSeriesReader.h>
#include <itkMetaDataObject.h>

#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <limits>
#include <sstream>

#include "core/child_probe.h"
#include "core/json_object.h"
#include "dicom_geometry.h"
#include "dicom_prescan.h"

namespace tvcast {

namespace fs = std::filesystem;

namespace {

[[noreturn]] void fail(const fs::path& p, const std::string& what) { throw InputError(p.string() + ": " + what); }

std::string tag(const itk::GDCMImageIO* io, const char* key) {
  std::string v;
  if (!const_cast<itk::GDCMImageIO*>(io)->GetValueFromTag(key, v)) return "";
  while (!v.empty() && (v.back() == ' ' || v.back() == '\0')) v.pop_back();
  return v;
}

// Bytes present in the file after the last pixel data (7FE0,0010) element header.
std::size_t pixelBytesInFile(const fs::path& file) {
  std::ifstream in(file, std::ios::binary);
  const std::string bytes((std::istreambuf_iterator<char>(in)), {});
  const std::string tagBytes("\xE0\x7F\x10\x00", 4);
  const std::size_t at = bytes.rfind(tagBytes);
  if (at == std::string::npos) return 0;
  // Explicit VR OB/OW/OF: tag, VR, 2 reserved, 4-byte length; implicit VR: tag, 4-byte length.
  const bool explicitVr = at + 6 <= bytes.size() && bytes[at + 4] == 'O';
  const std::size_t start = at + (explicitVr ? 12 : 8);
  return bytes.size() > start ? bytes.size() - start : 0;
}

// Header of one file, refusing objects that are not images.
itk::GDCMImageIO::Pointer header(const fs::path& file) {
  auto io = itk::GDCMImageIO::New();
  if (!io->CanReadFile(file.string().c_str())) fail(file, "not a readable DICOM file");
  io->SetFileName(file.string());
  try {
    io->ReadImageInformation();
  } catch (const itk::ExceptionObject& e) {
    fail(file, std::string("not a DICOM image (no readable pixel data): ") + e.GetDescription());
  }
  const std::string modality = tag(io, "0008|0060");
  if (modality == "RTSTRUCT" || modality == "RTPLAN")
    fail(file, "is an " + modality + " object, not an image");
  // GDCM reads a truncated pixel data element without complaint: compare its length.
  gdcm::ImageReader ir;
  ir.SetFileName(file.string().c_str());
  if (!ir.Read()) fail(file, "cannot read the image (truncated or corrupt?)");
  const gdcm::DataSet& ds = ir.GetFile().GetDataSet();
  const gdcm::Tag pixelData(0x7fe0, 0x0010);
  if (!ds.FindDataElement(pixelData)) fail(file, "has no pixel data (7FE0,0010): not an image");
  if (!ds.GetDataElement(pixelData).GetVL().IsUndefined()) {  // native (not encapsulated) pixel data
    const std::size_t expected = ir.GetImage().GetBufferLength(), held = pixelBytesInFile(file);
    if (held < expected)
      fail(file, "truncated: the pixel data holds " + std::to_string(held) + " bytes of " + std::to_string(expected));
  }
  return io;
}

template <class ImageT>
Sequence toSequence(const fs::path& where, const ImageT* image, const std::string& name, itk::IOComponentEnum component) {
  const auto size = image->GetLargestPossibleRegion().GetSize();
  const Dims dims{int(size[0]), int(size[1]), int(size[2])};
  glm::dvec3 spacing, origin;
  glm::dmat3 dir;
  for (int a = 0; a < 3; ++a) {
    spacing[a] = image->GetSpacing()[unsigned(a)];
    origin[a] = image->GetOrigin()[unsigned(a)];
    for (int r = 0; r < 3; ++r) dir[a][r] = image->GetDirection()(unsigned(r), unsigned(a));
  }
  for (int a = 0; a < 3; ++a)
    if (!std::isfinite(spacing[a]) || !(spacing[a] > 0)) fail(where, "pixel spacing or slice spacing is not positive");
  if (!std::isfinite(glm::determinant(dir)) || std::abs(glm::determinant(dir)) < 1e-6)
    fail(where, "the image orientation (0020,0037) is singular");
  const float* px = image->GetBufferPointer();
  double lo = std::numeric_limits<double>::infinity(), hi = -lo;
  bool integral = true;
  for (std::size_t i = 0; i < dims.count(); ++i) {
    if (!std::isfinite(px[i])) fail(where, "voxel " + std::to_string(i) + " is NaN or infinite");
    lo = std::min(lo, double(px[i]));
    hi = std::max(hi, double(px[i]));
    integral = integral && px[i] == std::floor(px[i]);
  }
  VoxelType type = VoxelType::Float32;
  const bool integerFile = component != itk::IOComponentEnum::FLOAT && component != itk::IOComponentEnum::DOUBLE;
  if (integral && lo >= 0 && hi <= 255 && component == itk::IOComponentEnum::UCHAR) type = VoxelType::UInt8;
  else if (integral && integerFile && lo >= 0 && hi <= 65535) type = VoxelType::UInt16;
  Volume v(dims, type, makeWorldFromIndex(spacing, origin, dir));
  for (std::size_t i = 0; i < dims.count(); ++i) v.set(i, px[i]);
  Sequence s = Sequence::fromFrames(name, {std::move(v)});
  s.setValueRange({lo, hi});
  return s;
}

void registerGdcm() {
  static const bool once = [] {
    itk::GDCMImageIOFactory::RegisterOneFactory();
    gdcm::Trace::WarningOff();  // problems are reported as errors naming the file instead
    itk::Object::GlobalWarningDisplayOff();
    return true;
  }();
  (void)once;
}

// The pixels of one file read through `io` (its header()).
itk::Image<float, 3>::Pointer readPixels(const fs::path& file, const itk::GDCMImageIO::Pointer& io) {
  auto reader = itk::ImageFileReader<itk::Image<float, 3>>::New();
  reader->SetImageIO(io);
  reader->SetFileName(file.string());
  try {
    reader->Update();
  } catch (const itk::ExceptionObject& e) {
    fail(file, std::string("cannot read the pixel data (truncated or corrupt?): ") + e.GetDescription());
  }
  return reader->GetOutput();
}

// Reads a file as loadDicom will, header and pixels: what a child process does first (core/child_probe.h).
void readWhole(const fs::path& file) {
  checkDicomLengths(file);  // before GDCM allocates what a corrupt length asks
  readPixels(file, header(file));
}

// A folder of symbolic links to chosen files, removed with the object: GDCM's series scan takes a
// folder, and must see only files that cannot stop the process.
struct LinkFolder {
  fs::path dir;
  explicit LinkFolder(const std::vector<fs::path>& files) {
    static int n = 0;
    dir = fs::temp_directory_path() / ("tvcast-dicom-" + std::to_string(::getpid()) + "-" + std::to_string(n++));
    fs::remove_all(dir);
    fs::create_directories(dir);
    for (std::size_t i = 0; i < files.size(); ++i) fs::create_symlink(fs::absolute(files[i]), dir / std::to_string(i));
  }
  ~LinkFolder() {
    std::error_code ec;
    fs::remove_all(dir, ec);
  }
};

}  // namespace

std::vector<DicomSeries> listDicomSeries(const fs::path& dir, std::vector<std::string>* skipped) {
  registerGdcm();
  if (!fs::is_directory(dir)) fail(dir, "not a folder");
  // Every file of the folder is read in a child process first; those that fail are left out.
  std::vector<fs::path> all, good;
  for (const auto& e : fs::directory_iterator(dir))
    if (e.is_regular_file()) all.push_back(e.path());
  std::sort(all.begin(), all.end());
  const std::vector<std::string> why = probeInChildren(all, readWhole, "the DICOM parser");
  for (std::size_t i = 0; i < all.size(); ++i) {
    if (why[i].empty()) good.push_back(all[i]);
    else if (skipped) skipped->push_back(why[i].rfind(all[i].string(), 0) == 0 ? why[i] : all[i].string() + ": " + why[i]);
  }
  const LinkFolder links(good);
  auto names = itk::GDCMSeriesFileNames::New();
  names->SetUseSeriesDetails(false);
  names->SetDirectory(links.dir.string());
  std::vector<DicomSeries> out;
  for (const auto& uid : names->GetSeriesUIDs()) {
    DicomSeries s;
    s.uid = uid;
    for (const auto& f : names->GetFileNames(uid)) s.files.push_back(good.at(std::stoul(fs::path(f).filename().string())));
    if (s.files.empty()) continue;
    auto io = itk::GDCMImageIO::New();
    io->SetFileName(s.files.front().string());
    try {
      io->ReadImageInformation();
    } catch (const itk::ExceptionObject&) {
      continue;  // not an image series
    }
    s.description = tag(io, "0008|103e");
    s.modality = tag(io, "0008|0060");
    if (s.modality == "RTSTRUCT" || s.modality == "RTPLAN") continue;
    out.push_back(std::move(s));
  }
  return out;
}

Sequence loadDicom(const fs::path& path, const std::string& choice, std::size_t memoryLimit) {
  registerGdcm();
  if (!fs::exists(path)) fail(path, "no such file or folder");
  using Image3 = itk::Image<float, 3>;
  if (!fs::is_directory(path)) {
    const std::string why = probeInChildren({path}, readWhole, "the DICOM parser").front();
    if (!why.empty()) throw InputError(why.rfind(path.string(), 0) == 0 ? why : path.string() + ": " + why);
    checkDicomGeometry({path}, path);
    auto io = header(path);
    std::size_t n = 1;
    for (unsigned a = 0; a < io->GetNumberOfDimensions(); ++a) n *= io->GetDimensions(a);
    if (double(n) * 4.0 > double(memoryLimit)) fail(path, "the image needs more memory than the limit");
    return toSequence(path, readPixels(path, io).GetPointer(), path.filename().string(), io->GetComponentType());
  }
  std::vector<std::string> skipped;
  const auto series = listDicomSeries(path, &skipped);
  if (series.empty()) {
    std::string list;
    for (const auto& s : skipped) list += "\n  " + s;
    fail(path, "no DICOM image series in this folder" + (skipped.empty() ? std::string() : "; files left out:" + list));
  }
  for (const auto& s : skipped) std::fprintf(stderr, "tvcast: warning: %s; left out\n", s.c_str());
  const DicomSeries* pick = nullptr;
  if (choice.empty()) {
    if (series.size() > 1) {
      std::string list;
      for (const auto& s : series) list += "\n  " + s.uid + " \"" + s.description + "\" (" + s.modality + ", " + std::to_string(s.files.size()) + " files)";
      fail(path, std::to_string(series.size()) + " series in this folder; choose one by UID or description:" + list);
    }
    pick = &series.front();
  } else {
    for (const auto& s : series)
      if (s.uid == choice || s.description == choice) {
        if (pick) fail(path, "more than one series matches \"" + choice + "\"; choose by UID");
        pick = &s;
      }
    if (!pick) fail(path, "no series with UID or description \"" + choice + "\"");
  }
  checkDicomGeometry(pick->files, path);
  auto io = header(pick->files.front());
  std::size_t n = pick->files.size();
  for (unsigned a = 0; a < std::min(2u, io->GetNumberOfDimensions()); ++a) n *= io->GetDimensions(a);
  if (double(n) * 4.0 > double(memoryLimit)) fail(path, "the series needs more memory than the limit");
  auto reader = itk::ImageSeriesReader<Image3>::New();
  reader->SetImageIO(itk::GDCMImageIO::New());
  std::vector<std::string> files;
  for (const auto& f : pick->files) files.push_back(f.string());
  reader->SetFileNames(files);
  try {
    reader->Update();
  } catch (const itk::ExceptionObject& e) {
    fail(path, std::string("cannot read series ") + pick->uid + ": " + e.GetDescription());
  }
  return toSequence(path, reader->GetOutput(), pick->description.empty() ? pick->uid : pick->description,
                    io->GetComponentType());
}

void writeDicomSeries(const fs::path& dir, const Volume& volume, const std::string& seriesUid,
                      const std::string& description) {
  registerGdcm();
  fs::create_directories(dir);
  using Image2 = itk::Image<std::uint16_t, 2>;
  const Dims d = volume.dims();
  const glm::dmat4& w = volume.worldFromIndex();
  glm::dvec3 spacing, axis[3];
  for (int a = 0; a < 3; ++a) {
    axis[a] = glm::dvec3(w[a]);
    spacing[a] = glm::length(axis[a]);
    axis[a] /= spacing[a];
  }
  gdcm::UIDGenerator gen;
  const std::string study = gen.Generate(), frame = gen.Generate();
  for (int k = 0; k < d.z; ++k) {
    auto slice = Image2::New();
    Image2::SizeType size;
    size[0] = itk::SizeValueType(d.x);
    size[1] = itk::SizeValueType(d.y);
    slice->SetRegions(Image2::RegionType(size));
    Image2::SpacingType sp;  // GDCM writes (0028,0030) from the image's spacing
    sp[0] = spacing.x;
    sp[1] = spacing.y;
    slice->SetSpacing(sp);
    slice->Allocate();
    std::uint16_t* out = slice->GetBufferPointer();
    for (int j = 0; j < d.y; ++j)
      for (int i = 0; i < d.x; ++i) *out++ = std::uint16_t(volume.get(i, j, k));
    auto io = itk::GDCMImageIO::New();
    io->KeepOriginalUIDOn();
    itk::MetaDataDictionary dict;
    const glm::dvec3 pos(w * glm::dvec4(0, 0, k, 1));
    auto put = [&dict](const char* key, const std::string& v) { itk::EncapsulateMetaData<std::string>(dict, key, v); };
    std::ostringstream p, o, s;
    p.precision(10);
    o.precision(10);
    s.precision(10);
    p << pos.x << "\\" << pos.y << "\\" << pos.z;
    o << axis[0].x << "\\" << axis[0].y << "\\" << axis[0].z << "\\" << axis[1].x << "\\" << axis[1].y << "\\" << axis[1].z;
    s << spacing.y << "\\" << spacing.x;  // (0028,0030) is row spacing, then column spacing
    put("0008|0016", "1.2.840.10008.5.1.4.1.1.4");  // MR Image Storage
    put("0008|0018", gen.Generate());
    put("0008|0060", "MR");
    put("0008|103e", description);
    put("0020|000d", study);
    put("0020|000e", seriesUid);
    put("0020|0052", frame);
    put("0020|0013", std::to_string(k + 1));
    put("0020|0032", p.str());
    put("0020|0037", o.str());
    put("0028|0030", s.str());
    put("0018|0050", std::to_string(spacing.z));
    slice->SetMetaDataDictionary(dict);  // the writer hands the image's dictionary to the IO
    auto writer = itk::ImageFileWriter<Image2>::New();
    writer->SetImageIO(io);
    writer->SetInput(slice);
    writer->SetFileName((dir / ("slice" + std::to_string(1000 + k) + ".dcm")).string());
    try {
      writer->Update();
    } catch (const itk::ExceptionObject& e) {
      throw std::runtime_error(dir.string() + ": cannot write DICOM: " + e.GetDescription());
    }
  }
}

}  // namespace tvcast
