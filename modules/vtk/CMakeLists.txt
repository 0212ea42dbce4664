# The optional vtk module (docs/vtk.md): VTK readers and vtkImageData <-> Volume. Two targets:
# - voxflow_vtk_io: a static library of the readers and the conversion, for the VTK integration
#   (integrations/vtk: vtkVoxflowVolumeMapper) and the tests;
# - voxflow_vtk_module: the readers as a run-time module (libvoxflow_vtk_module.so), loaded by
#   voxflow::loadModule("vtk") when a workspace reads a VTK format. It binds to the voxflow code
#   of the executable that loads it (which exports its symbols), so it links VTK only.
# Like every module it knows no processor (test Docs.ModulesIncludeNoProcessor).
set(VOXFLOW_VTK_READER_SOURCES src/image_data.cpp src/readers.cpp src/vti_reader.cpp)

add_library(voxflow_vtk_io STATIC ${VOXFLOW_VTK_READER_SOURCES})
add_library(voxflow::vtk_io ALIAS voxflow_vtk_io)
target_include_directories(voxflow_vtk_io PUBLIC $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
                           $<INSTALL_INTERFACE:include>)
target_link_libraries(voxflow_vtk_io
  PUBLIC voxflow::core voxflow::io VTK::CommonCore VTK::CommonDataModel
  PRIVATE VTK::IOImage VTK::IOLegacy VTK::IOXML voxflow_warnings)

add_library(voxflow_vtk_module MODULE ${VOXFLOW_VTK_READER_SOURCES} src/module.cpp)
target_include_directories(voxflow_vtk_module PRIVATE include
  $<TARGET_PROPERTY:voxflow_core,INTERFACE_INCLUDE_DIRECTORIES>
  $<TARGET_PROPERTY:voxflow_io,INTERFACE_INCLUDE_DIRECTORIES>)
target_link_libraries(voxflow_vtk_module PRIVATE glm::glm VTK::CommonCore VTK::CommonDataModel
  VTK::CommonExecutionModel VTK::IOImage VTK::IOLegacy VTK::IOXML voxflow_warnings)
set_target_properties(voxflow_vtk_module PROPERTIES
  LIBRARY_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/modules
  CXX_VISIBILITY_PRESET hidden)
