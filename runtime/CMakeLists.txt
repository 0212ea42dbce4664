# voxflow's C++ entry point for programs (docs/cpp-api.md): voxflow::Session over the
# processors, the GL backends and the evaluator.
add_library(voxflow_runtime src/session.cpp)
add_library(voxflow::runtime ALIAS voxflow_runtime)
target_include_directories(voxflow_runtime PUBLIC $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
                           $<INSTALL_INTERFACE:include>)
target_link_libraries(voxflow_runtime PUBLIC voxflow::processors PRIVATE voxflow_warnings)
