#include "rigid_registration.h"

#include <itkAffineTransform.h>
#include <itkMultiThreaderBase.h>
#include <itkCenteredTransformInitializer.h>
#include <itkEuler3DTransform.h>
#include <itkImage.h>
#include <itkImageRegistrationMethodv4.h>
#include <itkMattesMutualInformationImageToImageMetricv4.h>
#include <itkRegistrationParameterScalesFromPhysicalShift.h>
#include <itkRegularStepGradientDescentOptimizerv4.h>

#include <stdexcept>

namespace tvcast {

namespace {
using Image = itk::Image<float, 3>;

Image::Pointer toItk(const Volume& v) {
  auto image = Image::New();
  Image::SizeType size;
  size[0] = itk::SizeValueType(v.dims().x);
  size[1] = itk::SizeValueType(v.dims().y);
  size[2] = itk::SizeValueType(v.dims().z);
  image->SetRegions(Image::RegionType(size));
  const glm::dmat4& w = v.worldFromIndex();
  Image::SpacingType spacing;
  Image::PointType origin;
  Image::DirectionType direction;
  for (unsigned a = 0; a < 3; ++a) {
    const glm::dvec3 axis(w[int(a)]);
    spacing[a] = glm::length(axis);
    origin[a] = w[3][int(a)];
    for (unsigned r = 0; r < 3; ++r) direction(r, a) = axis[int(r)] / spacing[a];
  }
  image->SetSpacing(spacing);
  image->SetOrigin(origin);
  image->SetDirection(direction);
  image->Allocate();
  float* out = image->GetBufferPointer();
  for (std::size_t i = 0; i < v.dims().count(); ++i) out[i] = float(v.get(i));
  return image;
}

constexpr int kSamplingSeed = 121212;

// Mattes MI whose value and derivative are summed in one work unit. Its work units add their
// joint-PDF derivatives into one buffer under a try-lock, in whatever order they get it, so with
// more than one the float sums, and the transform, depend on scheduling. The metric's
// SetMaximumNumberOfWorkUnits(1) does not prevent it: it caps the threads, while its threaders
// split the samples into the work units their multi-threader had when made (ITK 5.2), which only
// a subclass can set.
class SingleUnitMattes : public itk::MattesMutualInformationImageToImageMetricv4<Image, Image> {
 public:
  ITK_DISALLOW_COPY_AND_MOVE(SingleUnitMattes);
  using Self = SingleUnitMattes;
  using Superclass = itk::MattesMutualInformationImageToImageMetricv4<Image, Image>;
  using Pointer = itk::SmartPointer<Self>;
  itkNewMacro(Self)

 protected:
  SingleUnitMattes() {
    this->m_SparseGetValueAndDerivativeThreader->SetNumberOfWorkUnits(1);
    this->m_DenseGetValueAndDerivativeThreader->SetNumberOfWorkUnits(1);
  }
  ~SingleUnitMattes() override = default;
};

template <class Transform>
RegistrationResult run(const Volume& fixedVolume, const Volume& movingVolume, const RegistrationOptions& o) {
  const auto fixed = toItk(fixedVolume), moving = toItk(movingVolume);
  using Metric = SingleUnitMattes;
  using Optimizer = itk::RegularStepGradientDescentOptimizerv4<double>;
  using Registration = itk::ImageRegistrationMethodv4<Image, Image, Transform>;
  auto transform = Transform::New();
  auto init = itk::CenteredTransformInitializer<Transform, Image, Image>::New();
  init->SetTransform(transform);
  init->SetFixedImage(fixed);
  init->SetMovingImage(moving);
  init->GeometryOn();
  init->InitializeTransform();

  auto metric = Metric::New();
  metric->SetNumberOfHistogramBins(itk::SizeValueType(o.histogramBins));
  auto optimizer = Optimizer::New();
  optimizer->SetLearningRate(2.0);
  optimizer->SetMinimumStepLength(1e-4);
  optimizer->SetRelaxationFactor(0.6);
  optimizer->SetNumberOfIterations(itk::SizeValueType(o.iterations));
  optimizer->SetReturnBestParametersAndValue(true);
  auto scales = itk::RegistrationParameterScalesFromPhysicalShift<Metric>::New();
  scales->SetMetric(metric);
  optimizer->SetScalesEstimator(scales);

  auto reg = Registration::New();
  reg->SetFixedImage(fixed);
  reg->SetMovingImage(moving);
  reg->SetMetric(metric);
  reg->SetOptimizer(optimizer);
  reg->SetInitialTransform(transform);
  reg->InPlaceOn();
  const int levels = std::clamp(o.levels, 1, 3);
  typename Registration::ShrinkFactorsArrayType shrink{static_cast<itk::SizeValueType>(levels)};
  typename Registration::SmoothingSigmasArrayType sigmas{static_cast<itk::SizeValueType>(levels)};
  for (int l = 0; l < levels; ++l) {
    const int s = 1 << (levels - 1 - l);
    shrink[unsigned(l)] = itk::SizeValueType(s);
    sigmas[unsigned(l)] = double(s) / 2.0;
  }
  reg->SetNumberOfLevels(itk::SizeValueType(levels));
  reg->SetShrinkFactorsPerLevel(shrink);
  reg->SetSmoothingSigmasPerLevel(sigmas);
  reg->SetMetricSamplingStrategy(Registration::MetricSamplingStrategyEnum::REGULAR);
  reg->SetMetricSamplingPercentage(o.samplingRate);
  // The regular grid's samples are jittered; ITK seeds the jitter from a process-wide counter by
  // default, so a result would depend on what the process registered before. A fixed seed: the
  // same samples, and the same transform, in every run.
  reg->MetricSamplingReinitializeSeed(kSamplingSeed);

  RegistrationResult r;
  {
    auto m0 = Metric::New();
    m0->SetNumberOfHistogramBins(itk::SizeValueType(o.histogramBins));
    m0->SetFixedImage(fixed);
    m0->SetMovingImage(moving);
    auto t0 = Transform::New();
    t0->SetParameters(transform->GetParameters());
    t0->SetFixedParameters(transform->GetFixedParameters());
    m0->SetMovingTransform(t0);
    m0->Initialize();
    r.metricBefore = m0->GetValue();
  }
  try {
    reg->Update();
  } catch (const itk::ExceptionObject& e) {
    throw std::runtime_error(std::string("registration failed: ") + e.GetDescription());
  }
  r.metricAfter = optimizer->GetValue();
  r.iterations = int(optimizer->GetCurrentIteration());
  const auto& M = transform->GetMatrix();
  const auto& off = transform->GetOffset();
  for (int row = 0; row < 3; ++row) {
    for (int c = 0; c < 3; ++c) r.fixedToMoving[c][row] = M(unsigned(row), unsigned(c));
    r.fixedToMoving[3][row] = off[unsigned(row)];
  }
  return r;
}
}  // namespace

RegistrationResult registerVolumes(const Volume& fixed, const Volume& moving, const RegistrationOptions& o) {
  // ITK's default pool threader hands out work dynamically, so the metric's sums (and the result)
  // could depend on scheduling; the platform threader splits the work the same way every run.
  itk::MultiThreaderBase::SetGlobalDefaultThreader(itk::MultiThreaderBase::ThreaderEnum::Platform);
  // ITK's filters take their thread count from the global default when made; it is put back after.
  struct ThreadCount {
    itk::ThreadIdType before = itk::MultiThreaderBase::GetGlobalDefaultNumberOfThreads();
    explicit ThreadCount(int threads) {
      if (threads > 0) itk::MultiThreaderBase::SetGlobalDefaultNumberOfThreads(itk::ThreadIdType(threads));
    }
    ~ThreadCount() { itk::MultiThreaderBase::SetGlobalDefaultNumberOfThreads(before); }
  } threadCount(o.threads);
  return o.affine ? run<itk::AffineTransform<double, 3>>(fixed, moving, o) : run<itk::Euler3DTransform<double>>(fixed, moving, o);
}

}  // namespace tvcast
