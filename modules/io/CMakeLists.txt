add_library(voxflow_io
  src/volume_readers.cpp src/nifti_ccp4_readers.cpp src/tiff_stack_reader.cpp src/vti_reader.cpp src/volume_generators.cpp src/image_io.cpp)
add_library(voxflow::io ALIAS voxflow_io)
target_include_directories(voxflow_io PUBLIC include)
target_link_libraries(voxflow_io PUBLIC voxflow::core PRIVATE PkgConfig::OpenImageIO ZLIB::ZLIB
                      TBB::tbb voxflow_warnings)
