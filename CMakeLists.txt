cmake_minimum_required(VERSION 3.25)
project(voxflow VERSION 0.1.0 LANGUAGES C CXX)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)

option(VOXFLOW_WARNINGS_AS_ERRORS "Treat compiler warnings as errors" OFF)
option(VOXFLOW_BUILD_TESTS "Build the GoogleTest suite" ON)
option(VOXFLOW_FUZZ "Build the libFuzzer targets (the fuzz preset; needs clang)" OFF)
# Shared libraries (the `shared` preset) instead of static ones. Installed programs and libraries
# find theirs relative to themselves ($ORIGIN), so a prefix can be moved whole.
option(VOXFLOW_SHARED_LIBS "Build voxflow's libraries as shared libraries" OFF)
set(BUILD_SHARED_LIBS ${VOXFLOW_SHARED_LIBS})
include(GNUInstallDirs)
set(CMAKE_INSTALL_RPATH "$ORIGIN;$ORIGIN/../${CMAKE_INSTALL_LIBDIR}")
set(CMAKE_BUILD_RPATH_USE_ORIGIN ON)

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


# The Python package (python/, docs/python.md): nanobind from the interpreter's packages (the
# Makefile's build/python-venv; scikit-build-core's build environment for `pip install .`).
# Its extension links voxflow's static libraries, so they are compiled position-independent.
set(VOXFLOW_WITH_PYTHON AUTO CACHE STRING "Build the Python package (AUTO, ON, OFF)")
set(VOXFLOW_HAVE_PYTHON OFF)
if(NOT VOXFLOW_WITH_PYTHON STREQUAL "OFF")
  find_package(Python 3.9 COMPONENTS Interpreter Development.Module QUIET)
  if(Python_FOUND)
    execute_process(COMMAND "${Python_EXECUTABLE}" -m nanobind --cmake_dir
                    OUTPUT_VARIABLE VOXFLOW_NANOBIND_DIR OUTPUT_STRIP_TRAILING_WHITESPACE
                    RESULT_VARIABLE VOXFLOW_NANOBIND_FOUND ERROR_QUIET)
    if(VOXFLOW_NANOBIND_FOUND EQUAL 0)
      find_package(nanobind CONFIG QUIET PATHS "${VOXFLOW_NANOBIND_DIR}" NO_DEFAULT_PATH)
    endif()
  endif()
  if(nanobind_FOUND)
    set(VOXFLOW_HAVE_PYTHON ON)
    set(CMAKE_POSITION_INDEPENDENT_CODE ON)
    message(STATUS "voxflow: Python ${Python_VERSION} with nanobind ${nanobind_VERSION}: building the Python package")
  elseif(VOXFLOW_WITH_PYTHON STREQUAL "ON")
    message(FATAL_ERROR "voxflow: the Python package needs Python >= 3.9 with its headers and "
                        "nanobind (pip install nanobind); Python_EXECUTABLE=${Python_EXECUTABLE}")
  else()
    message(STATUS "voxflow: Python with nanobind not found: the Python package not built")
  endif()
endif()

# An optional part's library: VOXFLOW_WITH_<X> = AUTO (built when found), ON (required) or OFF.
# Sets VOXFLOW_HAVE_<X> and says what is built. A macro, so that the package's variables
# (GDCM_INCLUDE_DIRS, ...) reach the part's CMakeLists.
macro(voxflow_optional_part option have package what)
  cmake_parse_arguments(VOXFLOW_PART "" "VERSION" "COMPONENTS" ${ARGN})
  set(${have} OFF)
  if(NOT ${option} STREQUAL "OFF")
    set(VOXFLOW_PART_ARGS ${package} ${VOXFLOW_PART_VERSION})
    if(${option} STREQUAL "ON")
      list(APPEND VOXFLOW_PART_ARGS REQUIRED)
    else()
      list(APPEND VOXFLOW_PART_ARGS QUIET)
    endif()
    if(VOXFLOW_PART_COMPONENTS)
      list(APPEND VOXFLOW_PART_ARGS COMPONENTS ${VOXFLOW_PART_COMPONENTS})
    endif()
    find_package(${VOXFLOW_PART_ARGS})
    if(${package}_FOUND)
      set(${have} ON)
      message(STATUS "voxflow: ${package} found: building ${what}")
    else()
      message(STATUS "voxflow: ${package} not found: ${what} not built")
    endif()
  endif()
endmacro()

# Optional: MPI for voxflow-mpi, sort-last rendering over ranks (docs/distributed.md; Debian:
# libopenmpi-dev). Without it the distributed module still builds (partition and compositing).
set(VOXFLOW_WITH_MPI AUTO CACHE STRING "Build voxflow-mpi (AUTO, ON, OFF)")
voxflow_optional_part(VOXFLOW_WITH_MPI VOXFLOW_HAVE_MPI MPI "voxflow-mpi" COMPONENTS CXX)

add_subdirectory(modules/core)
add_subdirectory(modules/distributed)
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
if(VOXFLOW_HAVE_MPI)
  add_subdirectory(apps/voxflow-mpi)
endif()


# The optional vtk module and the VTK-embedded application (docs/vtk.md), with VTK 9 (Debian 12:
# libvtk9-dev).
set(VOXFLOW_WITH_VTK AUTO CACHE STRING "Build the vtk module and apps/vtk-embed (AUTO, ON, OFF)")
set(VOXFLOW_VTK_COMPONENTS CommonCore CommonDataModel CommonExecutionModel CommonMath ImagingCore
    IOImage IOLegacy IOXML RenderingCore RenderingOpenGL2 RenderingVolume RenderingVolumeOpenGL2
    RenderingAnnotation RenderingFreeType FiltersModeling FiltersSources InteractionStyle)
voxflow_optional_part(VOXFLOW_WITH_VTK VOXFLOW_HAVE_VTK VTK "the vtk module and apps/vtk-embed"
                      VERSION 9 COMPONENTS ${VOXFLOW_VTK_COMPONENTS})
if(VOXFLOW_HAVE_VTK)
  add_subdirectory(modules/vtk)
  add_subdirectory(integrations/vtk)
  add_subdirectory(apps/vtk-embed)
endif()

# The optional vdb module (OpenVDB; Debian: libopenvdb-dev, which also needs
# libboost-iostreams-dev). Debian installs FindOpenVDB.cmake with the library, not in CMake's
# module folder.
set(VOXFLOW_WITH_OPENVDB AUTO CACHE STRING "Build the vdb module (AUTO, ON, OFF)")
list(APPEND CMAKE_MODULE_PATH /usr/lib/${CMAKE_LIBRARY_ARCHITECTURE}/cmake/OpenVDB /usr/lib/cmake/OpenVDB)
voxflow_optional_part(VOXFLOW_WITH_OPENVDB VOXFLOW_HAVE_OPENVDB OpenVDB "the vdb module")
if(VOXFLOW_HAVE_OPENVDB)
  add_subdirectory(modules/vdb)
endif()

# The optional dicom module (GDCM; Debian: libgdcm-dev; docs/dicom.md). GDCM's package also
# describes its VTK bridge, which voxflow does not use.
set(VOXFLOW_WITH_GDCM AUTO CACHE STRING "Build the dicom module (AUTO, ON, OFF)")
set(GDCM_SKIP_USE_VTK ON)
voxflow_optional_part(VOXFLOW_WITH_GDCM VOXFLOW_HAVE_GDCM GDCM "the dicom module (DICOM reading)")
if(VOXFLOW_HAVE_GDCM)
  add_subdirectory(modules/dicom)
endif()

if(VOXFLOW_HAVE_PYTHON)
  add_subdirectory(python)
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
