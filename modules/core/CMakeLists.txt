add_library(voxflow_core
  src/background.cpp
  src/error.cpp src/sizes.cpp src/output_file.cpp src/yaml_load.cpp src/volume.cpp src/transfer_function.cpp src/transfer_function_authoring.cpp src/colormap_tables.cpp src/camera.cpp src/light_field_camera.cpp src/image.cpp
  src/property.cpp src/processor.cpp src/registry.cpp src/network.cpp src/evaluator.cpp
  src/workspace.cpp src/modules.cpp)
add_library(voxflow::core ALIAS voxflow_core)
target_include_directories(voxflow_core PUBLIC include)
target_link_libraries(voxflow_core PUBLIC glm::glm yaml-cpp TBB::tbb PRIVATE voxflow_warnings)
target_link_libraries(voxflow_core PRIVATE ${CMAKE_DL_LIBS})
# Where the build puts optional modules (found there when running from the build tree).
target_compile_definitions(voxflow_core PRIVATE VOXFLOW_MODULE_DIR="${PROJECT_BINARY_DIR}/modules")
