# The optional dicom module (GDCM; Debian: libgdcm-dev; docs/dicom.md), as the vtk module: a
# static library for programs and tests that link it, and a run-time module
# (libvoxflow_dicom_module.so) that the voxflow program loads when a workspace reads DICOM.
set(VOXFLOW_DICOM_SOURCES src/dicom_reader.cpp src/dicom_structure.cpp src/siemens_csa.cpp)

add_library(voxflow_dicom STATIC ${VOXFLOW_DICOM_SOURCES})
add_library(voxflow::dicom ALIAS voxflow_dicom)
target_include_directories(voxflow_dicom PUBLIC $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
                           $<INSTALL_INTERFACE:include>)
target_include_directories(voxflow_dicom SYSTEM PRIVATE ${GDCM_INCLUDE_DIRS})
target_link_libraries(voxflow_dicom PUBLIC voxflow::core voxflow::io
                      PRIVATE gdcmMSFF ZLIB::ZLIB voxflow_warnings)

# runIsolated (voxflow/core/isolated.hpp) is compiled in: the program that loads the module
# links only the core objects it uses itself, and it does not use that one.
add_library(voxflow_dicom_module MODULE ${VOXFLOW_DICOM_SOURCES} src/module.cpp
            ${PROJECT_SOURCE_DIR}/modules/core/src/isolated.cpp)
target_include_directories(voxflow_dicom_module PRIVATE include
  $<TARGET_PROPERTY:voxflow_core,INTERFACE_INCLUDE_DIRECTORIES>
  $<TARGET_PROPERTY:voxflow_io,INTERFACE_INCLUDE_DIRECTORIES>)
target_include_directories(voxflow_dicom_module SYSTEM PRIVATE ${GDCM_INCLUDE_DIRS})
target_link_libraries(voxflow_dicom_module PRIVATE glm::glm gdcmMSFF ZLIB::ZLIB voxflow_warnings)
set_target_properties(voxflow_dicom_module PROPERTIES
  LIBRARY_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/modules
  CXX_VISIBILITY_PRESET hidden)
