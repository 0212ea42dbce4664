#pragma once
// A VTK render window on voxflow's own context (docs/vtk.md, "VTK on EGL without X"): voxflow
// creates a surfaceless EGL context, VTK adopts it with InitializeFromCurrentContext(), and both
// draw into VTK's framebuffer. No X server is involved. Multisampling is off (the volume mapper
// reads VTK's depth buffer).
#include <memory>

#include <vtkGenericOpenGLRenderWindow.h>
#include <vtkSmartPointer.h>
#include <glm/glm.hpp>

namespace voxflow::gl {
class Context;
}

namespace voxflow::vtk {

// Makes `context` current and returns a window of `size` pixels that renders into it. Throws
// voxflow::Error (Backend) when VTK cannot use the context.
vtkSmartPointer<vtkGenericOpenGLRenderWindow> makeOffscreenWindow(gl::Context& context,
                                                                  glm::ivec2 size);

}  // namespace voxflow::vtk
