# The optional vdb module (OpenVDB .vdb files; docs/user-guide.md "Data"), as the vtk module:
# a static library for programs and tests that link it, and a run-time module
# (libvoxflow_vdb_module.so) that the voxflow program loads when a workspace reads a .vdb.
add_library(voxflow_vdb STATIC src/openvdb_reader.cpp)
add_library(voxflow::vdb ALIAS voxflow_vdb)
target_include_directories(voxflow_vdb PUBLIC $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
                           $<INSTALL_INTERFACE:include>)
target_link_libraries(voxflow_vdb PUBLIC voxflow::core voxflow::io PRIVATE OpenVDB::openvdb
                      TBB::tbb voxflow_warnings)

# runIsolated (voxflow/core/isolated.hpp) is compiled in: the program that loads the module
# links only the core objects it uses itself, and it does not use that one.
add_library(voxflow_vdb_module MODULE src/openvdb_reader.cpp src/module.cpp
            ${PROJECT_SOURCE_DIR}/modules/core/src/isolated.cpp)
target_include_directories(voxflow_vdb_module PRIVATE include
  $<TARGET_PROPERTY:voxflow_core,INTERFACE_INCLUDE_DIRECTORIES>
  $<TARGET_PROPERTY:voxflow_io,INTERFACE_INCLUDE_DIRECTORIES>)
target_link_libraries(voxflow_vdb_module PRIVATE glm::glm OpenVDB::openvdb TBB::tbb
                      voxflow_warnings)
# Default visibility: with hidden symbols the module's copies of OpenVDB's inline template code
# (type info included) differ from libopenvdb's, and casting the grids libopenvdb made crashes.
set_target_properties(voxflow_vdb_module PROPERTIES
  LIBRARY_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/modules)
