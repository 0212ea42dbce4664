add_library(voxflow_io
  src/byte_source.cpp src/gzip.cpp src/volume_formats.cpp src/volume_readers.cpp src/nifti_ccp4_readers.cpp src/tiff_stack_reader.cpp src/nrrd_reader.cpp src/header_fields.cpp src/stored_voxels.cpp src/world_frame.cpp src/sparse_volume.cpp src/volume_generators.cpp src/image_io.cpp src/region_reading.cpp)
add_library(voxflow::io ALIAS voxflow_io)
target_include_directories(voxflow_io PUBLIC $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
                           $<INSTALL_INTERFACE:include>)
target_link_libraries(voxflow_io PUBLIC voxflow::core PRIVATE PkgConfig::OpenImageIO ZLIB::ZLIB
                      TBB::tbb voxflow_warnings)
# NanoVDB is header-only (Debian: libnanovdb-dev); without it .nvdb files are a clear error.
find_path(VOXFLOW_NANOVDB_INCLUDE nanovdb/NanoVDB.h)
if(VOXFLOW_NANOVDB_INCLUDE)
  target_sources(voxflow_io PRIVATE src/nanovdb_reader.cpp)
  target_include_directories(voxflow_io SYSTEM PRIVATE ${VOXFLOW_NANOVDB_INCLUDE})
  target_compile_definitions(voxflow_io PRIVATE NANOVDB_USE_ZIP)
  message(STATUS "voxflow: NanoVDB found: .nvdb files are read")
else()
  target_sources(voxflow_io PRIVATE src/nanovdb_missing.cpp)
  message(STATUS "voxflow: NanoVDB not found (libnanovdb-dev): .nvdb files are not read")
endif()
