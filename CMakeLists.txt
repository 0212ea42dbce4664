cmake_minimum_required(VERSION 3.25)
project(voxflow VERSION 0.1.0 LANGUAGES C CXX)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)

option(VOXFLOW_WARNINGS_AS_ERRORS "Treat compiler warnings as errors" OFF)
option(VOXFLOW_BUILD_TESTS "Build the GoogleTest suite" ON)
option(VOXFLOW_FUZZ "Build the libFuzzer targets (the fuzz preset; needs clang)" OFF)

find_package(Threads REQUIRED)
find_package(glm REQUIRED)
find_package(yaml-cpp REQUIRED)
# Debian 12's OpenImageIO CMake package names /usr/include/opencv4 in its interface, which does
# not exist without OpenCV; its pkg-config file is clean, so use that.
find_package(PkgConfig REQUIRED)
pkg_check_modules(OpenImageIO REQUIRED IMPORTED_TARGET OpenImageIO)
find_package(TBB REQUIRED)
find_package(ZLIB REQUIRED)
# Debian's python3-glad generates the GL loader; use the system interpreter, which has it.
find_program(VOXFLOW_GLAD_PYTHON NAMES python3 PATHS /usr/bin NO_DEFAULT_PATH REQUIRED)

# Warnings for voxflow's own targets (generated code is compiled without them).
add_library(voxflow_warnings INTERFACE)
target_compile_options(voxflow_warnings INTERFACE
  -Wall -Wextra -Wpedantic -Wshadow -Wnon-virtual-dtor -Wcast-align -Woverloaded-virtual
  # GCC 12 reports false -Wrestrict positives inside std::string at -O3 (GCC bug 105329).
  $<$<AND:$<CXX_COMPILER_ID:GNU>,$<VERSION_LESS:$<CXX_COMPILER_VERSION>,13>>:-Wno-restrict>
  $<$<BOOL:${VOXFLOW_WARNINGS_AS_ERRORS}>:-Werror>)


add_subdirectory(modules/core)
add_subdirectory(modules/ess)
add_subdirectory(modules/gl)
add_subdirectory(modules/io)
add_subdirectory(modules/reference)
add_subdirectory(modules/raycasting)
add_subdirectory(modules/lightfield)
add_subdirectory(modules/bvh)
add_subdirectory(modules/lookingglass)
add_subdirectory(processors)
add_subdirectory(runtime)
add_subdirectory(apps/voxflow)

# The optional vtk module and the VTK-embedded application (docs/vtk.md), built when VTK 9 is
# found (Debian 12: libvtk9-dev). VOXFLOW_WITH_VTK=ON makes VTK required, OFF leaves it out.
set(VOXFLOW_WITH_VTK AUTO CACHE STRING "Build the vtk module and apps/vtk-embed (AUTO, ON, OFF)")
set(VOXFLOW_VTK_COMPONENTS CommonCore CommonDataModel CommonExecutionModel CommonMath ImagingCore IOImage
    IOLegacy IOXML RenderingCore RenderingOpenGL2 RenderingVolume RenderingVolumeOpenGL2
    RenderingAnnotation RenderingFreeType FiltersModeling FiltersSources InteractionStyle)
set(VOXFLOW_HAVE_VTK OFF)
if(NOT VOXFLOW_WITH_VTK STREQUAL "OFF")
  if(VOXFLOW_WITH_VTK STREQUAL "ON")
    find_package(VTK 9 REQUIRED COMPONENTS ${VOXFLOW_VTK_COMPONENTS})
  else()
    find_package(VTK 9 QUIET COMPONENTS ${VOXFLOW_VTK_COMPONENTS})
  endif()
  if(VTK_FOUND)
    set(VOXFLOW_HAVE_VTK ON)
    message(STATUS "voxflow: VTK ${VTK_VERSION} found: building the vtk module and apps/vtk-embed")
    add_subdirectory(modules/vtk)
    add_subdirectory(integrations/vtk)
    add_subdirectory(apps/vtk-embed)
  else()
    message(STATUS "voxflow: VTK not found: the vtk module and apps/vtk-embed are not built")
  endif()
endif()

# The optional vdb module (OpenVDB; Debian: libopenvdb-dev, which also needs
# libboost-iostreams-dev): built when OpenVDB is found. VOXFLOW_WITH_OPENVDB as VOXFLOW_WITH_VTK.
set(VOXFLOW_WITH_OPENVDB AUTO CACHE STRING "Build the vdb module (AUTO, ON, OFF)")
set(VOXFLOW_HAVE_OPENVDB OFF)
if(NOT VOXFLOW_WITH_OPENVDB STREQUAL "OFF")
  # Debian installs FindOpenVDB.cmake with the library, not in CMake's module folder.
  list(APPEND CMAKE_MODULE_PATH /usr/lib/${CMAKE_LIBRARY_ARCHITECTURE}/cmake/OpenVDB /usr/lib/cmake/OpenVDB)
  if(VOXFLOW_WITH_OPENVDB STREQUAL "ON")
    find_package(OpenVDB REQUIRED)
  else()
    find_package(OpenVDB QUIET)
  endif()
  if(OpenVDB_FOUND)
    set(VOXFLOW_HAVE_OPENVDB ON)
    message(STATUS "voxflow: OpenVDB ${OpenVDB_VERSION} found: building the vdb module")
    add_subdirectory(modules/vdb)
  else()
    message(STATUS "voxflow: OpenVDB not found: the vdb module is not built")
  endif()
endif()

# The optional dicom module (GDCM; Debian: libgdcm-dev): built when GDCM is found.
# VOXFLOW_WITH_GDCM as VOXFLOW_WITH_VTK.
set(VOXFLOW_WITH_GDCM AUTO CACHE STRING "Build the dicom module (AUTO, ON, OFF)")
set(VOXFLOW_HAVE_GDCM OFF)
if(NOT VOXFLOW_WITH_GDCM STREQUAL "OFF")
  # GDCM's package describes its VTK bridge too, which voxflow does not use.
  set(GDCM_SKIP_USE_VTK ON)
  if(VOXFLOW_WITH_GDCM STREQUAL "ON")
    find_package(GDCM REQUIRED)
  else()
    find_package(GDCM QUIET)
  endif()
  if(GDCM_FOUND)
    set(VOXFLOW_HAVE_GDCM ON)
    message(STATUS "voxflow: GDCM ${GDCM_MAJOR_VERSION}.${GDCM_MINOR_VERSION}.${GDCM_BUILD_VERSION} found: building the dicom module")
    add_subdirectory(modules/dicom)
  else()
    message(STATUS "voxflow: GDCM not found: the dicom module is not built (DICOM is not read)")
  endif()
endif()

include(cmake/install.cmake)

if(VOXFLOW_FUZZ)
  add_subdirectory(tests/fuzz)
endif()

if(VOXFLOW_BUILD_TESTS)
  enable_testing()
  find_package(GTest REQUIRED)
  add_subdirectory(tests)
endif()

# Benchmark drivers (bench/README.md).
add_executable(voxflow_ess_bench bench/ess_bench.cpp)
target_link_libraries(voxflow_ess_bench PRIVATE voxflow::ess voxflow::io voxflow_warnings)
add_executable(voxflow_bvh_bench bench/bvh_bench.cpp)
target_link_libraries(voxflow_bvh_bench PRIVATE voxflow::bvh voxflow::ess voxflow::io voxflow_warnings)
