#include "voxflow/vtk/offscreen_window.hpp"

#include "voxflow/core/error.hpp"
#include "voxflow/gl/context.hpp"

// Debian 12's VTK 9.1 initialises GL through the system GLEW, built for GLX: glewInit() loads
// the GL functions (through glvnd, whose stubs dispatch to the current EGL context too) and then
// calls glxewInit(), which fails when no X display is current, as with a surfaceless EGL context,
// and VTK then refuses the context. A program on EGL needs no GLX extensions: this definition
// (exported from the executable, see CMakeLists.txt; libGLEW calls it through its PLT) answers
// glxewInit() with success. It is linked into every program that makes an offscreen window.
extern "C" __attribute__((visibility("default"))) unsigned int glxewInit() {
  return 0;  // GLEW_OK
}

namespace voxflow::vtk {

vtkSmartPointer<vtkGenericOpenGLRenderWindow> makeOffscreenWindow(gl::Context& context,
                                                                  glm::ivec2 size) {
  context.makeCurrent();
  auto window = vtkSmartPointer<vtkGenericOpenGLRenderWindow>::New();
  window->SetSize(size.x, size.y);
  window->SetMultiSamples(0);
  window->SetOffScreenRendering(1);
  if (!window->InitializeFromCurrentContext()) {
    throw Error("VTK could not adopt voxflow's " + context.description() + " context", {},
                ErrorKind::Backend);
  }
  window->SetIsCurrent(true);
  return window;
}

}  // namespace voxflow::vtk
