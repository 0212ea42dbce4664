# An application outside voxflow's tree that uses an installed voxflow (docs/cpp-api.md):
# tests/consumer/run.sh installs the build into a temporary prefix and builds this project
# against it with find_package(voxflow).
cmake_minimum_required(VERSION 3.25)
project(voxflow_consumer LANGUAGES C CXX)
set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)

find_package(voxflow 0.1 CONFIG REQUIRED COMPONENTS core vtk)
message(STATUS "voxflow ${VOXFLOW_VERSION} from ${voxflow_DIR}")

# A workspace run through the C++ API.
add_executable(run_workspace run_workspace.cpp)
target_link_libraries(run_workspace PRIVATE voxflow::runtime)

# vtkVoxflowVolumeMapper in a VTK program with VTK geometry.
add_executable(vtk_mapper vtk_mapper.cpp)
target_link_libraries(vtk_mapper PRIVATE voxflow::vtk VTK::ImagingCore VTK::FiltersModeling
                      VTK::IOImage VTK::RenderingOpenGL2)
vtk_module_autoinit(TARGETS vtk_mapper MODULES VTK::RenderingOpenGL2)
