add_library(voxflow_cli STATIC cli.cpp describe.cpp quality.cpp bench.cpp info.cpp)
target_compile_definitions(voxflow_cli PRIVATE VOXFLOW_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
target_include_directories(voxflow_cli PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(voxflow_cli PUBLIC voxflow::runtime voxflow::reference PRIVATE voxflow_warnings)

add_executable(voxflow main.cpp)
target_link_libraries(voxflow PRIVATE voxflow_cli voxflow_warnings)
# Optional modules (libvoxflow_<name>_module.so) bind to the executable's voxflow code.
set_target_properties(voxflow PROPERTIES ENABLE_EXPORTS ON)
