add_library(voxflow_lightfield src/brick_schedule.cpp)
add_library(voxflow::lightfield ALIAS voxflow_lightfield)
target_include_directories(voxflow_lightfield PUBLIC $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
                           $<INSTALL_INTERFACE:include>)
target_link_libraries(voxflow_lightfield PUBLIC voxflow::core voxflow::ess
                      PRIVATE TBB::tbb voxflow_warnings)
