// VTK's vtkFixedPointVolumeRayCastMapper rendering the animation tvcast exported
// (`tvcast export STUDY --out DIR`): the same frames, transfer function, camera, step and image
// size, the data changed at every frame, offscreen. Writes OUT/frame_NNNN.png and OUT/peer.json
// with the seconds per frame (rendering only: neither reading nor writing PNG is timed).
//
//   vtk_peer EXPORT_DIR OUT_DIR [--threads N]
#include <vtkCamera.h>
#include <vtkColorTransferFunction.h>
#include <vtkFixedPointVolumeRayCastMapper.h>
#include <vtkImageData.h>
#include <vtkNew.h>
#include <vtkPNGWriter.h>
#include <vtkPiecewiseFunction.h>
#include <vtkRenderWindow.h>
#include <vtkRenderer.h>
#include <vtkVolume.h>
#include <vtkVolumeProperty.h>
#include <vtkWindowToImageFilter.h>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <stdexcept>
#include <string>
#include <vector>

namespace fs = std::filesystem;

int main(int argc, char** argv) {
  try {
    if (argc < 3) throw std::runtime_error("usage: vtk_peer EXPORT_DIR OUT_DIR [--threads N]");
    const fs::path in = argv[1], out = argv[2];
    int threads = 2;
    for (int i = 3; i + 1 < argc; i += 2)
      if (std::string(argv[i]) == "--threads") threads = std::stoi(argv[i + 1]);
    std::ifstream jf(in / "export.json");
    if (!jf) throw std::runtime_error((in / "export.json").string() + ": cannot open");
    const nlohmann::json j = nlohmann::json::parse(jf);
    const nlohmann::json& m = j["modalities"][0];
    const std::string type = m["type"];
    if (type != "uint8" && type != "uint16") throw std::runtime_error("vtk_peer renders uint8 and uint16 volumes only");
    const int nx = m["dims"][0], ny = m["dims"][1], nz = m["dims"][2];
    const auto& w = m["world_from_index"];
    // vtkImageData has no direction: an axis that runs against the world's (e.g. an RAS NIfTI's x
    // and y in LPS) is flipped, its voxels copied in reverse and its origin moved to the far end.
    double spacing[3], origin[3];
    bool flip[3];
    const int n[3] = {nx, ny, nz};
    for (int a = 0; a < 3; ++a) {
      spacing[a] = std::sqrt(double(w[0][a]) * double(w[0][a]) + double(w[1][a]) * double(w[1][a]) + double(w[2][a]) * double(w[2][a]));
      for (int r = 0; r < 3; ++r)
        if (r != a && std::abs(double(w[r][a])) > 1e-9)
          throw std::runtime_error("vtk_peer: the grid is not axis-aligned (vtkFixedPointVolumeRayCastMapper has no direction)");
      flip[a] = double(w[a][a]) < 0;
      origin[a] = double(w[a][3]) + (flip[a] ? (n[a] - 1) * double(w[a][a]) : 0.0);
    }
    vtkNew<vtkImageData> image;
    image->SetDimensions(nx, ny, nz);
    image->SetSpacing(spacing);
    image->SetOrigin(origin);
    image->AllocateScalars(type == "uint8" ? VTK_UNSIGNED_CHAR : VTK_UNSIGNED_SHORT, 1);
    const std::size_t bytes = std::size_t(nx) * ny * nz * (type == "uint8" ? 1 : 2);

    vtkNew<vtkPiecewiseFunction> opacity;
    vtkNew<vtkColorTransferFunction> color;
    for (const auto& row : m["table"]) {
      opacity->AddPoint(row[0], row[1]);
      color->AddRGBPoint(row[0], row[2], row[3], row[4]);
    }
    vtkNew<vtkVolumeProperty> property;
    property->SetScalarOpacity(opacity);
    property->SetColor(color);
    property->SetInterpolationTypeToLinear();
    if (m.contains("shading")) {  // VTK's default light is a headlight, as tvcast's without "light"
      const auto& sh = m["shading"];
      if (!sh["light"].is_null()) throw std::runtime_error("vtk_peer lights with the headlight only");
      property->ShadeOn();
      property->SetAmbient(double(sh["ambient"]));
      property->SetDiffuse(double(sh["diffuse"]));
      property->SetSpecular(double(sh["specular"]));
      property->SetSpecularPower(double(sh["shininess"]));
    } else {
      property->ShadeOff();
    }
    property->SetScalarOpacityUnitDistance(double(m["opacity_unit_mm"]));

    vtkNew<vtkFixedPointVolumeRayCastMapper> mapper;
    mapper->SetInputData(image);
    mapper->SetAutoAdjustSampleDistances(0);
    mapper->SetSampleDistance(double(j["step_mm"]));
    mapper->SetImageSampleDistance(1.0);
    mapper->SetNumberOfThreads(threads);
    vtkNew<vtkVolume> volume;
    volume->SetMapper(mapper);
    volume->SetProperty(property);

    vtkNew<vtkRenderer> renderer;
    renderer->AddVolume(volume);
    renderer->SetBackground(double(j["background"][0]), double(j["background"][1]), double(j["background"][2]));
    vtkCamera* cam = renderer->GetActiveCamera();
    const auto& c = j["camera"];
    cam->SetPosition(double(c["eye"][0]), double(c["eye"][1]), double(c["eye"][2]));
    cam->SetFocalPoint(double(c["center"][0]), double(c["center"][1]), double(c["center"][2]));
    cam->SetViewUp(double(c["up"][0]), double(c["up"][1]), double(c["up"][2]));
    cam->SetViewAngle(double(c["fov_deg"]));
    if (c["projection"] == "orthographic") throw std::runtime_error("vtk_peer renders perspective views only");
    vtkNew<vtkRenderWindow> window;
    window->SetOffScreenRendering(1);
    window->AddRenderer(renderer);
    window->SetSize(int(j["width"]), int(j["height"]));
    renderer->ResetCameraClippingRange();

    fs::create_directories(out);
    nlohmann::json result;
    result["threads"] = threads;
    result["mapper"] = "vtkFixedPointVolumeRayCastMapper";
    result["seconds"] = nlohmann::json::array();
    std::vector<char> buffer(bytes);
    for (std::size_t f = 0; f < m["files"].size(); ++f) {
      std::ifstream raw(in / std::string(m["files"][f]), std::ios::binary);
      if (!raw.read(buffer.data(), std::streamsize(bytes))) throw std::runtime_error("cannot read frame " + std::to_string(f));
      const std::size_t bpv = type == "uint8" ? 1 : 2;
      char* dst = static_cast<char*>(image->GetScalarPointer());
      for (int k = 0; k < nz; ++k)
        for (int jj = 0; jj < ny; ++jj)
          for (int i = 0; i < nx; ++i) {
            const int si = flip[0] ? nx - 1 - i : i, sj = flip[1] ? ny - 1 - jj : jj, sk = flip[2] ? nz - 1 - k : k;
            const std::size_t from = ((std::size_t(sk) * ny + sj) * nx + si) * bpv, to = ((std::size_t(k) * ny + jj) * nx + i) * bpv;
            std::memcpy(dst + to, buffer.data() + from, bpv);
          }
      image->Modified();
      const auto t0 = std::chrono::steady_clock::now();
      window->Render();
      result["seconds"].push_back(std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count());
      vtkNew<vtkWindowToImageFilter> grab;
      grab->SetInput(window);
      grab->ReadFrontBufferOff();
      grab->Update();
      vtkNew<vtkPNGWriter> png;
      char name[64];
      std::snprintf(name, sizeof name, "frame_%04zu.png", f);
      png->SetFileName((out / name).string().c_str());
      png->SetInputConnection(grab->GetOutputPort());
      png->Write();
    }
    std::ofstream(out / "peer.json") << result.dump(1) << "\n";
    return 0;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "vtk_peer: %s\n", e.what());
    return 1;
  }
}
