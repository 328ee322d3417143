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
}  // namespace

glm::dmat4 readTransformFile(const std::filesystem::path& path) {
  if (!std::filesystem::exists(path)) fail(path, "no such transform file");
  registerTransformIo();
  auto reader = itk::TransformFileReaderTemplate<double>::New();
  reader->SetFileName(path.string());
  try {
    reader->Update();
  } catch (const itk::ExceptionObject& e) {
    fail(path, std::string("cannot read the transform: ") + e.GetDescription());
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
