# Sort-last rendering over ranks (docs/distributed.md): the brick partition, visibility order and
# compositing, independent of the transport; the MPI transport only where MPI is found.
add_library(voxflow_distributed src/partition.cpp src/compositing.cpp src/distributed_render.cpp
            src/ranges_over_ranks.cpp)
add_library(voxflow::distributed ALIAS voxflow_distributed)
target_include_directories(voxflow_distributed PUBLIC $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
                           $<INSTALL_INTERFACE:include>)
target_link_libraries(voxflow_distributed PUBLIC voxflow::core PRIVATE voxflow::io voxflow_warnings)

if(VOXFLOW_HAVE_MPI)
  add_library(voxflow_mpi src/mpi_render.cpp)
  add_library(voxflow::mpi ALIAS voxflow_mpi)
  target_include_directories(voxflow_mpi PUBLIC $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
                             $<INSTALL_INTERFACE:include>)
  target_link_libraries(voxflow_mpi PUBLIC voxflow::distributed PRIVATE MPI::MPI_CXX voxflow_warnings)
endif()
