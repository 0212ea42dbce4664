add_library(voxflow_processors
  register_processors.cpp
  sources/volume_source.cpp
  sources/volume_sequence_source.cpp
  raycasting/entry_exit_points.cpp
  raycasting/multi_view_entry_exit_points.cpp
  raycasting/volume_raycaster.cpp
  raycasting/reference_raycaster.cpp
  octree/octree_raycaster.cpp
  lightfield/brick_light_field_raycaster.cpp
  bvh/bvh_raycaster.cpp
  lookingglass/looking_glass_swizzler.cpp
  lookingglass/quilt_source.cpp
  output/image_export.cpp
  ess/ess_info_generator.cpp)
add_library(voxflow::processors ALIAS voxflow_processors)
# Installed under include/voxflow/processors (cmake/install.cmake): "raycasting/volume_raycaster.hpp".
target_include_directories(voxflow_processors PUBLIC $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}>
                           $<INSTALL_INTERFACE:include/voxflow/processors>)
target_link_libraries(voxflow_processors PUBLIC voxflow::core voxflow::gl voxflow::io voxflow::ess voxflow::distributed voxflow::raycasting voxflow::lightfield voxflow::bvh voxflow::lookingglass voxflow::reference
                      PRIVATE TBB::tbb voxflow_warnings)
