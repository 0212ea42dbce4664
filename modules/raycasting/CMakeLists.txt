add_library(voxflow_raycasting src/raycaster_base.cpp src/sampling_loop_cpu.cpp)
add_library(voxflow::raycasting ALIAS voxflow_raycasting)
target_include_directories(voxflow_raycasting PUBLIC $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
                           $<INSTALL_INTERFACE:include>)
target_link_libraries(voxflow_raycasting PUBLIC voxflow::core voxflow::gl voxflow::ess voxflow::distributed
                      PRIVATE voxflow_warnings TBB::tbb)
