add_library(voxflow_bvh src/clustering.cpp src/bvh.cpp src/cell_codes.cpp)
add_library(voxflow::bvh ALIAS voxflow_bvh)
target_include_directories(voxflow_bvh PUBLIC $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
                           $<INSTALL_INTERFACE:include>)
target_link_libraries(voxflow_bvh PUBLIC voxflow::core
                      PRIVATE voxflow::ess TBB::tbb voxflow_warnings)
