// vtk-embed: a small VTK program that shows a .vti volume with voxflow's ray caster
// (vtkVoxflowVolumeMapper) together with ordinary VTK geometry (an outline and an axes actor),
// composited by depth, rendered offscreen into a PNG (docs/vtk.md).
//
// voxflow creates a surfaceless EGL context (no X server), and VTK adopts it through
// vtkGenericOpenGLRenderWindow::InitializeFromCurrentContext() (voxflow::vtk::makeOffscreenWindow),
// so VTK's geometry and voxflow's compute shaders share one context and one framebuffer.
#include <chrono>
#include <cstdio>
#include <iostream>
#include <sstream>
#include <string>
#include <vector>

#include <vtkActor.h>
#include <vtkAxesActor.h>
#include <vtkCamera.h>
#include <vtkCaptionActor2D.h>
#include <vtkColorTransferFunction.h>
#include <vtkCommand.h>
#include <vtkImageData.h>
#include <vtkNew.h>
#include <vtkOutlineFilter.h>
#include <vtkPNGWriter.h>
#include <vtkPiecewiseFunction.h>
#include <vtkPolyDataMapper.h>
#include <vtkProperty.h>
#include <vtkRenderer.h>
#include <vtkTransform.h>
#include <vtkUnsignedCharArray.h>
#include <vtkVolume.h>
#include <vtkVolumeProperty.h>
#include <vtkWindowToImageFilter.h>
#include <vtkXMLImageDataReader.h>

#include "voxflow/core/error.hpp"
#include "voxflow/core/output_file.hpp"
#include "voxflow/gl/context.hpp"
#include "voxflow/vtk/offscreen_window.hpp"
#include "voxflow/vtk/vtkVoxflowVolumeMapper.h"

namespace {

const char* kUsage =
    "usage: vtk-embed INPUT.vti -o OUTPUT.png [options]\n"
    "  --size WxH             image size (default 512x512)\n"
    "  --raycaster NAME       OctreeRaycaster (default), BvhRaycaster or VolumeRaycaster\n"
    "  --sampling-rate R      samples per voxel (default 1)\n"
    "  --opacity V:A,...      scalar opacity points (data values; default a ramp over the range)\n"
    "  --colors V:R:G:B,...   colour points (default white)\n"
    "  --nearest              nearest-neighbour interpolation (label volumes)\n"
    "  --shade                gradient shading\n"
    "  --azimuth DEG --elevation DEG   camera orbit after the reset (default 35, 25)\n"
    "  --no-outline --no-axes leave out the VTK geometry\n"
    "  --frames N             render N frames and report the mean time (default 1)\n";

struct Options {
  std::string input, output;
  int width = 512, height = 512;
  std::string raycaster = "OctreeRaycaster";
  double samplingRate = 1.0;
  std::string opacity, colors;
  bool nearest = false, shade = false, outline = true, axes = true;
  double azimuth = 35, elevation = 25;
  int frames = 1;
};

std::vector<std::vector<double>> parsePoints(const std::string& text, std::size_t arity,
                                             const std::string& option) {
  std::vector<std::vector<double>> points;
  std::stringstream items(text);
  std::string item;
  while (std::getline(items, item, ',')) {
    std::vector<double> values;
    std::stringstream parts(item);
    std::string part;
    while (std::getline(parts, part, ':')) {
      try {
        values.push_back(std::stod(part));
      } catch (const std::exception&) {
        throw voxflow::Error(option + ": '" + part + "' is not a number", {},
                             voxflow::ErrorKind::Usage);
      }
    }
    if (values.size() != arity) {
      throw voxflow::Error(option + ": expected " + std::to_string(arity) +
                               " ':'-separated numbers per point, got '" + item + "'",
                           {}, voxflow::ErrorKind::Usage);
    }
    points.push_back(values);
  }
  return points;
}

Options parse(int argc, char** argv) {
  Options o;
  auto usage = [](const std::string& m) {
    return voxflow::Error(m + "\n" + kUsage, {}, voxflow::ErrorKind::Usage);
  };
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    auto value = [&]() -> std::string {
      if (i + 1 >= argc) throw usage(a + " needs a value");
      return argv[++i];
    };
    auto number = [&]() {
      const std::string v = value();
      try {
        return std::stod(v);
      } catch (const std::exception&) {
        throw usage(a + ": '" + v + "' is not a number");
      }
    };
    if (a == "-o" || a == "--output") {
      o.output = value();
    } else if (a == "--size") {
      const std::string v = value();
      if (std::sscanf(v.c_str(), "%dx%d", &o.width, &o.height) != 2 || o.width < 1 ||
          o.height < 1) {
        throw usage("--size: expected WxH, got '" + v + "'");
      }
    } else if (a == "--raycaster") {
      o.raycaster = value();
    } else if (a == "--sampling-rate") {
      o.samplingRate = number();
    } else if (a == "--opacity") {
      o.opacity = value();
    } else if (a == "--colors") {
      o.colors = value();
    } else if (a == "--nearest") {
      o.nearest = true;
    } else if (a == "--shade") {
      o.shade = true;
    } else if (a == "--azimuth") {
      o.azimuth = number();
    } else if (a == "--elevation") {
      o.elevation = number();
    } else if (a == "--no-outline") {
      o.outline = false;
    } else if (a == "--no-axes") {
      o.axes = false;
    } else if (a == "--frames") {
      o.frames = static_cast<int>(number());
      if (o.frames < 1) throw usage("--frames must be at least 1");
    } else if (a == "-h" || a == "--help") {
      std::cout << kUsage;
      std::exit(0);
    } else if (!a.empty() && a[0] == '-') {
      throw usage("unknown option " + a);
    } else if (o.input.empty()) {
      o.input = a;
    } else {
      throw usage("more than one input given");
    }
  }
  if (o.input.empty() || o.output.empty())
    throw usage("an input .vti and -o OUTPUT.png are needed");
  return o;
}

// VTK reports errors on its output window; collect them so that they end the program.
class ErrorObserver : public vtkCommand {
 public:
  static ErrorObserver* New() { return new ErrorObserver; }
  void Execute(vtkObject*, unsigned long, void* data) override {
    if (data && message.empty()) message = static_cast<const char*>(data);
  }
  std::string message;
};

int run(const Options& o) {
  // voxflow's context first: VTK then adopts it (surfaceless EGL: no X server needed).
  auto context = voxflow::gl::Context::create(voxflow::gl::Backend::Egl);
  std::cerr << "vtk-embed: GL: " << context->description() << "\n";

  vtkNew<ErrorObserver> errors;
  vtkNew<vtkXMLImageDataReader> reader;
  reader->AddObserver(vtkCommand::ErrorEvent, errors);
  reader->SetFileName(o.input.c_str());
  reader->Update();
  vtkImageData* image = reader->GetOutput();
  if (!errors->message.empty() || !image || image->GetNumberOfPoints() == 0) {
    throw voxflow::Error("cannot read " + o.input + " as VTK image data" +
                         (errors->message.empty() ? "" : ": " + errors->message));
  }
  double range[2];
  image->GetScalarRange(range);
  int dims[3];
  image->GetDimensions(dims);
  std::cerr << "vtk-embed: " << o.input << ": " << dims[0] << "x" << dims[1] << "x" << dims[2]
            << ", values " << range[0] << " to " << range[1] << "\n";

  vtkNew<vtkPiecewiseFunction> opacity;
  if (o.opacity.empty()) {
    opacity->AddPoint(range[0], 0.0);
    opacity->AddPoint(range[0] + 0.2 * (range[1] - range[0]), 0.0);
    opacity->AddPoint(range[1], 0.6);
  } else {
    for (const auto& p : parsePoints(o.opacity, 2, "--opacity")) opacity->AddPoint(p[0], p[1]);
  }
  vtkNew<vtkColorTransferFunction> color;
  if (o.colors.empty()) {
    color->AddRGBPoint(range[0], 1, 1, 1);
  } else {
    for (const auto& p : parsePoints(o.colors, 4, "--colors")) {
      color->AddRGBPoint(p[0], p[1], p[2], p[3]);
    }
  }
  vtkNew<vtkVolumeProperty> property;
  property->SetScalarOpacity(opacity);
  property->SetColor(color);
  property->SetInterpolationType(o.nearest ? VTK_NEAREST_INTERPOLATION : VTK_LINEAR_INTERPOLATION);
  property->SetShade(o.shade ? 1 : 0);
  // VTK's opacity is per unit of world distance; one voxel is the natural unit here.
  double spacing[3];
  image->GetSpacing(spacing);
  property->SetScalarOpacityUnitDistance(std::min({spacing[0], spacing[1], spacing[2]}));

  vtkNew<vtkVoxflowVolumeMapper> mapper;
  mapper->SetVoxflowContext(context);
  mapper->SetRaycaster(o.raycaster.c_str());
  mapper->SetSamplingRate(o.samplingRate);
  mapper->SetInputConnection(reader->GetOutputPort());
  if (*mapper->GetLastError()) throw voxflow::Error(mapper->GetLastError());
  vtkNew<vtkVolume> volume;
  volume->SetMapper(mapper);
  volume->SetProperty(property);

  vtkNew<vtkRenderer> renderer;
  renderer->SetBackground(0.1, 0.1, 0.12);
  renderer->AddVolume(volume);
  double bounds[6];
  mapper->GetBounds(bounds);
  vtkNew<vtkOutlineFilter> outline;
  outline->SetInputConnection(reader->GetOutputPort());
  vtkNew<vtkPolyDataMapper> outlineMapper;
  outlineMapper->SetInputConnection(outline->GetOutputPort());
  vtkNew<vtkActor> outlineActor;
  outlineActor->SetMapper(outlineMapper);
  outlineActor->GetProperty()->SetColor(1.0, 0.8, 0.2);
  outlineActor->GetProperty()->SetLineWidth(2.0);
  if (o.outline) renderer->AddActor(outlineActor);
  vtkNew<vtkAxesActor> axes;
  const double size =
      0.4 * std::min({bounds[1] - bounds[0], bounds[3] - bounds[2], bounds[5] - bounds[4]});
  axes->SetTotalLength(size, size, size);
  axes->AxisLabelsOff();
  vtkNew<vtkTransform> place;
  // At the volume's centre: the axes cross its inside, so depth compositing shows.
  place->Translate(0.5 * (bounds[0] + bounds[1]), 0.5 * (bounds[2] + bounds[3]),
                   0.5 * (bounds[4] + bounds[5]));
  axes->SetUserTransform(place);
  if (o.axes) renderer->AddActor(axes);

  auto window = voxflow::vtk::makeOffscreenWindow(*context, {o.width, o.height});
  window->AddObserver(vtkCommand::ErrorEvent, errors);
  window->AddRenderer(renderer);

  renderer->ResetCamera();
  renderer->GetActiveCamera()->Azimuth(o.azimuth);
  renderer->GetActiveCamera()->Elevation(o.elevation);
  renderer->GetActiveCamera()->OrthogonalizeViewUp();
  renderer->ResetCameraClippingRange();

  double total = 0, voxflowMs = 0;
  for (int f = 0; f < o.frames; ++f) {
    const auto start = std::chrono::steady_clock::now();
    window->Render();
    total +=
        std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - start).count();
    voxflowMs += mapper->GetLastRenderTimeMs();
    if (*mapper->GetLastError()) throw voxflow::Error(mapper->GetLastError());
    if (!errors->message.empty()) throw voxflow::Error("VTK: " + errors->message);
  }
  std::cerr << "vtk-embed: " << o.raycaster << ", " << o.width << "x" << o.height << ": "
            << total / o.frames << " ms per frame, of which voxflow " << voxflowMs / o.frames
            << " ms\n";

  vtkNew<vtkWindowToImageFilter> grab;
  grab->SetInput(window);
  grab->SetInputBufferTypeToRGB();
  grab->ReadFrontBufferOff();
  grab->Update();
  // Encoded in memory, written whole or not at all (voxflow's output rule).
  vtkNew<vtkPNGWriter> writer;
  writer->WriteToMemoryOn();
  writer->SetInputConnection(grab->GetOutputPort());
  writer->AddObserver(vtkCommand::ErrorEvent, errors);
  writer->Write();
  if (!errors->message.empty() || writer->GetResult() == nullptr)
    throw voxflow::Error("cannot encode " + o.output + ": " + errors->message, {},
                         voxflow::ErrorKind::Output);
  voxflow::writeFileAtomically(o.output, writer->GetResult()->GetVoidPointer(0),
                               static_cast<std::size_t>(writer->GetResult()->GetNumberOfTuples()) *
                                   static_cast<std::size_t>(writer->GetResult()->GetNumberOfComponents()));
  std::cerr << "vtk-embed: wrote " << o.output << "\n";
  return 0;
}

int exitCode(voxflow::ErrorKind k) {
  switch (k) {
    case voxflow::ErrorKind::Input:
      return 1;
    case voxflow::ErrorKind::Usage:
      return 2;
    case voxflow::ErrorKind::Backend:
      return 3;
    case voxflow::ErrorKind::Output:
      return 4;
    case voxflow::ErrorKind::Resource:
      return 6;
  }
  return 1;
}

}  // namespace

int main(int argc, char** argv) {
  voxflow::installTemporaryFileCleanup();
  try {
    return run(parse(argc, argv));
  } catch (const voxflow::Error& e) {
    std::cerr << "vtk-embed: error: " << e.what() << "\n";
    return exitCode(e.kind());
  } catch (const std::exception& e) {
    std::cerr << "vtk-embed: error: " << e.what() << "\n";
    return 1;
  }
}
