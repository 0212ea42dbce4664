add_library(voxflow_core
  src/background.cpp
  src/error.cpp src/sizes.cpp src/output_file.cpp src/yaml_load.cpp src/volume.cpp src/transfer_function.cpp src/transfer_function_authoring.cpp src/colormap_tables.cpp src/camera.cpp src/light_field_camera.cpp src/image.cpp
  src/property.cpp src/processor.cpp src/registry.cpp src/network.cpp src/evaluator.cpp
  src/workspace.cpp src/modules.cpp src/isolated.cpp)
add_library(voxflow::core ALIAS voxflow_core)
# voxflow/core/version.hpp: the project's version (VOXFLOW_VERSION).
configure_file(${PROJECT_SOURCE_DIR}/cmake/version.hpp.in
               ${CMAKE_CURRENT_BINARY_DIR}/generated/voxflow/core/version.hpp @ONLY)
target_include_directories(voxflow_core PUBLIC $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
                           $<BUILD_INTERFACE:${CMAKE_CURRENT_BINARY_DIR}/generated>
                           $<INSTALL_INTERFACE:include>)
target_link_libraries(voxflow_core PUBLIC glm::glm yaml-cpp TBB::tbb PRIVATE voxflow_warnings)
target_link_libraries(voxflow_core PRIVATE ${CMAKE_DL_LIBS})
# Where the build puts optional modules (found there when running from the build tree). Not in
# a wheel's build (SKBUILD): the installed package finds its modules beside its extension, and
# pip's build folder must not stand in for them.
if(NOT SKBUILD)
  target_compile_definitions(voxflow_core PRIVATE VOXFLOW_MODULE_DIR="${PROJECT_BINARY_DIR}/modules")
endif()
