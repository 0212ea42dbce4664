add_library(voxflow_core
  src/background.cpp
  src/error.cpp src/volume.cpp src/transfer_function.cpp src/camera.cpp src/light_field_camera.cpp src/image.cpp
  src/property.cpp src/processor.cpp src/registry.cpp src/network.cpp src/evaluator.cpp
  src/workspace.cpp)
add_library(voxflow::core ALIAS voxflow_core)
target_include_directories(voxflow_core PUBLIC include)
target_link_libraries(voxflow_core PUBLIC glm::glm yaml-cpp TBB::tbb PRIVATE voxflow_warnings)
