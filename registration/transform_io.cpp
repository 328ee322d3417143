#include "transform_io.h"

#include <itkAffineTransform.h>
#include <itkHDF5TransformIOFactory.h>
#include <itkMatlabTransformIOFactory.h>
#include <itkTxtTransformIOFactory.h>
#include <itkMatrixOffsetTransformBase.h>
#include <itkTransformFactory.h>
#include <itkTransformFileReader.h>
#include <itkTransformFileWriter.h>

#include <cmath>

#include "core/child_probe.h"
#include <stdexcept>

namespace tvcast {

namespace {
using MatrixOffset = itk::MatrixOffsetTransformBase<double, 3, 3>;

// tvcast links ITK without its generated factory registration: register the transform IOs here.
void registerTransformIo() {
  static const bool once = [] {
    itk::TxtTransformIOFactory::RegisterOneFactory();
    itk::HDF5TransformIOFactory::RegisterOneFactory();
    itk::MatlabTransformIOFactory::RegisterOneFactory();
    itk::TransformFactoryBase::RegisterDefaultTransforms();
    return true;
  }();
  (void)once;
}

[[noreturn]] void fail(const std::filesystem::path& p, const std::string& what) {
  throw std::runtime_error(p.string() + ": " + what);
}

// An ITK description without its "ITK ERROR: Class(0x...): " prefix, on one line.
std::string plainItkMessage(const std::string& d) {
  std::string m = d;
  const std::size_t at = m.find("): ");
  if (m.rfind("ITK ERROR: ", 0) == 0 && at != std::string::npos) m = m.substr(at + 3);
  for (char& c : m)
    if (c == '\n' || c == '\r') c = ' ';
  while (!m.empty() && m.back() == ' ') m.pop_back();
  return m;
}
glm::dmat4 readWithItk(const std::filesystem::path& path);
}  // namespace

glm::dmat4 readTransformFile(const std::filesystem::path& path) {
  std::error_code ec;
  if (!std::filesystem::exists(path, ec)) fail(path, "no such transform file");
  if (!std::filesystem::is_regular_file(path, ec)) fail(path, "not a file (a transform file is .tfm, .txt, .mat or .h5)");
  // A transform file is a few hundred bytes (HDF5: a few KiB); refuse what cannot be one before
  // ITK reads it whole.
  if (std::filesystem::file_size(path, ec) > (std::uintmax_t(1) << 20)) fail(path, "larger than 1 MiB: not a transform file");
  // ITK's readers can crash on malformed files (a short Parameters line): read it in a child first.
  const std::string why = probeInChildren({path}, [](const std::filesystem::path& p) { readWithItk(p); },
                                          "the ITK transform reader")
                              .front();
  if (!why.empty())
    throw std::runtime_error(why.rfind(path.string(), 0) == 0 ? why : path.string() + ": cannot read the transform: " + why);
  return readWithItk(path);
}

namespace {

glm::dmat4 readWithItk(const std::filesystem::path& path) {
  registerTransformIo();
  auto reader = itk::TransformFileReaderTemplate<double>::New();
  reader->SetFileName(path.string());
  try {
    reader->Update();
  } catch (const itk::ExceptionObject& e) {
    fail(path, "cannot read the transform: " + plainItkMessage(e.GetDescription()));
  } catch (const std::exception& e) {  // ITK's text reader lets std::string errors through on malformed lines
    fail(path, std::string("cannot read the transform: a malformed line (") + e.what() + ")");
  }
  const auto* list = reader->GetTransformList();
  if (list->empty()) fail(path, "the file holds no transform");
  const auto* t = dynamic_cast<const MatrixOffset*>(list->front().GetPointer());
  if (!t) fail(path, std::string("transform type ") + list->front()->GetNameOfClass() + " is not a 3D affine transform");
  glm::dmat4 m(1.0);
  const auto& M = t->GetMatrix();
  const auto& off = t->GetOffset();
  for (int r = 0; r < 3; ++r) {
    for (int c = 0; c < 3; ++c) m[c][r] = M(r, c);
    m[3][r] = off[r];
  }
  for (int c = 0; c < 4; ++c)
    for (int r = 0; r < 4; ++r)
      if (!std::isfinite(m[c][r])) fail(path, "the transform has non-finite parameters");
  return m;
}

}  // namespace

void writeTransformFile(const std::filesystem::path& path, const glm::dmat4& m) {
  auto t = itk::AffineTransform<double, 3>::New();
  itk::AffineTransform<double, 3>::MatrixType M;
  itk::AffineTransform<double, 3>::OutputVectorType off;
  for (int r = 0; r < 3; ++r) {
    for (int c = 0; c < 3; ++c) M(r, c) = m[c][r];
    off[r] = m[3][r];
  }
  t->SetMatrix(M);
  t->SetOffset(off);
  registerTransformIo();
  auto writer = itk::TransformFileWriterTemplate<double>::New();
  writer->SetFileName(path.string());
  writer->SetInput(t);
  try {
    writer->Update();
  } catch (const itk::ExceptionObject& e) {
    fail(path, std::string("cannot write the transform: ") + e.GetDescription());
  }
}

}  // namespace tvcast
