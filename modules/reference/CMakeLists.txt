add_library(voxflow_reference src/reference_renderer.cpp src/image_metrics.cpp
                              src/converged_reference.cpp)
add_library(voxflow::reference ALIAS voxflow_reference)
target_include_directories(voxflow_reference PUBLIC $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
                           $<INSTALL_INTERFACE:include>)
target_link_libraries(voxflow_reference PUBLIC voxflow::core PRIVATE TBB::tbb PkgConfig::OpenImageIO
                      voxflow_warnings)
