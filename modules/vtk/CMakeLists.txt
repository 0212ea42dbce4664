# The optional vtk module (docs/vtk.md): VTK readers, vtkImageData conversion and the
# vtkVoxflowVolumeMapper. Two targets:
# - voxflow_vtk: a static library for VTK applications (apps/vtk-embed) that link voxflow;
# - voxflow_vtk_module: the readers as a run-time module (libvoxflow_vtk_module.so), loaded by
#   voxflow::loadModule("vtk") when a workspace reads a VTK format. It binds to the voxflow code
#   of the executable that loads it (which exports its symbols), so it links VTK only.
set(VOXFLOW_VTK_READER_SOURCES src/image_data.cpp src/readers.cpp)

add_library(voxflow_vtk STATIC ${VOXFLOW_VTK_READER_SOURCES}
  src/host_raycaster.cpp src/vtkVoxflowVolumeMapper.cpp src/offscreen_window.cpp)
add_library(voxflow::vtk ALIAS voxflow_vtk)
target_include_directories(voxflow_vtk PUBLIC include)
target_link_libraries(voxflow_vtk
  PUBLIC voxflow::core voxflow::gl voxflow::io VTK::CommonCore VTK::CommonDataModel
         VTK::RenderingCore VTK::RenderingVolume
         VTK::RenderingOpenGL2
  PRIVATE voxflow::processors VTK::IOImage VTK::IOLegacy ${CMAKE_DL_LIBS} voxflow_warnings)
# Programs that link this library export its glxewInit (src/offscreen_window.cpp) so libGLEW's
# glewInit calls it; the undefined-symbol option pulls the object in.
target_link_options(voxflow_vtk INTERFACE -Wl,--undefined=glxewInit
                    -Wl,--export-dynamic-symbol=glxewInit)

add_library(voxflow_vtk_module MODULE ${VOXFLOW_VTK_READER_SOURCES} src/module.cpp)
target_include_directories(voxflow_vtk_module PRIVATE include
  $<TARGET_PROPERTY:voxflow_core,INTERFACE_INCLUDE_DIRECTORIES>
  $<TARGET_PROPERTY:voxflow_io,INTERFACE_INCLUDE_DIRECTORIES>)
target_link_libraries(voxflow_vtk_module PRIVATE glm::glm VTK::CommonCore VTK::CommonDataModel
  VTK::CommonExecutionModel VTK::IOImage VTK::IOLegacy voxflow_warnings)
set_target_properties(voxflow_vtk_module PROPERTIES
  LIBRARY_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/modules
  CXX_VISIBILITY_PRESET hidden)
