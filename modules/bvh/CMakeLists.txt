add_library(voxflow_bvh src/clustering.cpp src/bvh.cpp)
add_library(voxflow::bvh ALIAS voxflow_bvh)
target_include_directories(voxflow_bvh PUBLIC include)
target_link_libraries(voxflow_bvh PUBLIC voxflow::core
                      PRIVATE TBB::tbb voxflow_warnings)
