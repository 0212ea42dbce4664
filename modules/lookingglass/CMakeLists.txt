add_library(voxflow_lookingglass src/calibration.cpp)
add_library(voxflow::lookingglass ALIAS voxflow_lookingglass)
target_include_directories(voxflow_lookingglass PUBLIC $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
                           $<INSTALL_INTERFACE:include>)
target_link_libraries(voxflow_lookingglass PUBLIC voxflow::core PRIVATE yaml-cpp voxflow_warnings)
