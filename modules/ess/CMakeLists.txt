add_library(voxflow_ess src/brick_info.cpp src/octree.cpp)
add_library(voxflow::ess ALIAS voxflow_ess)
target_include_directories(voxflow_ess PUBLIC $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
                           $<INSTALL_INTERFACE:include>)
target_link_libraries(voxflow_ess PUBLIC voxflow::core PRIVATE TBB::tbb voxflow_warnings)
