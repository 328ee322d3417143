#include "nifti_writer.h"

#include <itkImage.h>
#include <itkImageFileWriter.h>
#include <itkNiftiImageIO.h>

#include <stdexcept>

namespace tvcast {

namespace {
template <class T>
void writeTyped(const std::filesystem::path& file, const std::vector<Volume>& frames, double timeStep) {
  using Image4 = itk::Image<T, 4>;
  const Volume& first = frames.front();
  const Dims d = first.dims();
  auto image = Image4::New();
  typename Image4::SizeType size;
  size[0] = itk::SizeValueType(d.x);
  size[1] = itk::SizeValueType(d.y);
  size[2] = itk::SizeValueType(d.z);
  size[3] = frames.size();
  image->SetRegions(typename Image4::RegionType(size));
  const glm::dmat4& w = first.worldFromIndex();
  typename Image4::SpacingType spacing;
  typename Image4::PointType origin;
  typename Image4::DirectionType direction;
  direction.SetIdentity();
  for (int a = 0; a < 3; ++a) {
    const glm::dvec3 axis(w[a]);
    spacing[unsigned(a)] = glm::length(axis);
    origin[unsigned(a)] = w[3][a];
    for (int r = 0; r < 3; ++r) direction(unsigned(r), unsigned(a)) = axis[r] / spacing[unsigned(a)];
  }
  spacing[3] = timeStep;
  origin[3] = 0.0;
  image->SetSpacing(spacing);
  image->SetOrigin(origin);
  image->SetDirection(direction);
  image->Allocate();
  T* out = image->GetBufferPointer();
  for (const Volume& f : frames)
    for (std::size_t i = 0; i < d.count(); ++i) *out++ = T(f.get(i));
  auto writer = itk::ImageFileWriter<Image4>::New();
  writer->SetImageIO(itk::NiftiImageIO::New());
  writer->SetFileName(file.string());
  writer->SetInput(image);
  try {
    writer->Update();
  } catch (const itk::ExceptionObject& e) {
    throw std::runtime_error(file.string() + ": cannot write NIfTI: " + e.GetDescription());
  }
}
}  // namespace

void writeNifti(const std::filesystem::path& file, const std::vector<Volume>& frames, double timeStep) {
  if (frames.empty()) throw std::invalid_argument(file.string() + ": no frames to write");
  const VoxelType t = frames.front().type();
  if (t == VoxelType::UInt8) writeTyped<unsigned char>(file, frames, timeStep);
  else if (t == VoxelType::UInt16) writeTyped<unsigned short>(file, frames, timeStep);
  else writeTyped<float>(file, frames, timeStep);
}

}  // namespace tvcast
