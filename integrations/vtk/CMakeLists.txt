# The VTK integration (docs/vtk.md): vtkVoxflowVolumeMapper, HostRaycaster (a voxflow network of
# processors that draws into a host's framebuffer) and offscreen VTK windows, for VTK
# applications (apps/vtk-embed) that link voxflow. An integration layer, not a module: it builds
# networks of processors, which modules never see.
add_library(voxflow_vtk STATIC src/host_raycaster.cpp src/vtkVoxflowVolumeMapper.cpp
  src/offscreen_window.cpp)
add_library(voxflow::vtk ALIAS voxflow_vtk)
target_include_directories(voxflow_vtk PUBLIC $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
                           $<INSTALL_INTERFACE:include>)
target_link_libraries(voxflow_vtk
  PUBLIC voxflow::vtk_io voxflow::core voxflow::gl voxflow::io VTK::CommonCore
         VTK::CommonDataModel VTK::RenderingCore VTK::RenderingVolume VTK::RenderingOpenGL2
  PRIVATE voxflow::processors ${CMAKE_DL_LIBS} voxflow_warnings)
# Programs that link this library export its glxewInit (src/offscreen_window.cpp) so libGLEW's
# glewInit calls it; the undefined-symbol option pulls the object in.
target_link_options(voxflow_vtk INTERFACE -Wl,--undefined=glxewInit
                    -Wl,--export-dynamic-symbol=glxewInit)
