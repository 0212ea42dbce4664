# `mpirun -n N voxflow-mpi run WORKSPACE`: one workspace rendered sort-last over N ranks
# (docs/distributed.md). Built where CMake finds MPI.
add_executable(voxflow-mpi main.cpp)
target_link_libraries(voxflow-mpi PRIVATE voxflow_cli voxflow::mpi MPI::MPI_CXX voxflow_warnings)
set_target_properties(voxflow-mpi PROPERTIES ENABLE_EXPORTS ON)
