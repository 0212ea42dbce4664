// vtk_mapper OUT.png: VTK's wavelet source rendered by vtkVoxflowVolumeMapper (voxflow's octree
// ray caster) with a VTK outline actor, offscreen on voxflow's EGL/OSMesa context.
#include <iostream>

#include <vtkActor.h>
#include <vtkCamera.h>
#include <vtkColorTransferFunction.h>
#include <vtkNew.h>
#include <vtkOutlineFilter.h>
#include <vtkPNGWriter.h>
#include <vtkPiecewiseFunction.h>
#include <vtkPolyDataMapper.h>
#include <vtkProperty.h>
#include <vtkRTAnalyticSource.h>
#include <vtkRenderer.h>
#include <vtkVolume.h>
#include <vtkVolumeProperty.h>
#include <vtkWindowToImageFilter.h>

#include "voxflow/core/error.hpp"
#include "voxflow/gl/context.hpp"
#include "voxflow/vtk/offscreen_window.hpp"
#include "voxflow/vtk/vtkVoxflowVolumeMapper.h"

int main(int argc, char** argv) {
  if (argc != 2) {
    std::cerr << "usage: vtk_mapper OUT.png\n";
    return 2;
  }
  try {
    auto context = voxflow::gl::Context::create(voxflow::gl::Backend::Auto);
    vtkNew<vtkRTAnalyticSource> wavelet;  // 21^3 scalars, about 37 .. 277
    wavelet->SetWholeExtent(-10, 10, -10, 10, -10, 10);
    vtkNew<vtkPiecewiseFunction> opacity;
    opacity->AddPoint(150, 0.0);
    opacity->AddPoint(277, 0.6);
    vtkNew<vtkColorTransferFunction> colour;
    colour->AddRGBPoint(150, 0.2, 0.4, 1.0);
    colour->AddRGBPoint(277, 1.0, 0.7, 0.2);
    vtkNew<vtkVolumeProperty> property;
    property->SetScalarOpacity(opacity);
    property->SetColor(colour);
    property->SetInterpolationTypeToLinear();
    vtkNew<vtkVoxflowVolumeMapper> mapper;
    mapper->SetVoxflowContext(context);
    mapper->SetRaycaster("OctreeRaycaster");
    mapper->SetInputConnection(wavelet->GetOutputPort());
    vtkNew<vtkVolume> volume;
    volume->SetMapper(mapper);
    volume->SetProperty(property);
    vtkNew<vtkOutlineFilter> outline;
    outline->SetInputConnection(wavelet->GetOutputPort());
    vtkNew<vtkPolyDataMapper> outlineMapper;
    outlineMapper->SetInputConnection(outline->GetOutputPort());
    vtkNew<vtkActor> outlineActor;
    outlineActor->SetMapper(outlineMapper);
    outlineActor->GetProperty()->SetColor(1.0, 1.0, 1.0);
    vtkNew<vtkRenderer> renderer;
    renderer->SetBackground(0.05, 0.05, 0.08);
    renderer->AddVolume(volume);
    renderer->AddActor(outlineActor);
    auto window = voxflow::vtk::makeOffscreenWindow(*context, {160, 120});
    window->AddRenderer(renderer);
    renderer->ResetCamera();
    renderer->GetActiveCamera()->Azimuth(30);
    renderer->GetActiveCamera()->Elevation(20);
    renderer->ResetCameraClippingRange();
    window->Render();
    if (*mapper->GetLastError()) throw voxflow::Error(mapper->GetLastError());
    vtkNew<vtkWindowToImageFilter> grab;
    grab->SetInput(window);
    grab->SetInputBufferTypeToRGB();
    grab->ReadFrontBufferOff();
    vtkNew<vtkPNGWriter> writer;
    writer->SetFileName(argv[1]);
    writer->SetInputConnection(grab->GetOutputPort());
    writer->Write();
    std::cout << "vtk_mapper: " << argv[1] << "\n";
    return 0;
  } catch (const voxflow::Error& e) {
    std::cerr << "vtk_mapper: " << e.what() << "\n";
    return 1;
  }
}
