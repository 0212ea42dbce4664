# libFuzzer targets for every parser voxflow exposes to files from elsewhere (issue 15,
# tests/fuzz/README.md). Built by the `fuzz` preset (clang, ASan + UBSan); `make fuzz` runs them.
add_library(voxflow_fuzz_inputs STATIC fuzz_inputs.cpp)
target_include_directories(voxflow_fuzz_inputs PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(voxflow_fuzz_inputs PUBLIC voxflow::core voxflow::io voxflow::lookingglass
                      ZLIB::ZLIB)

set(VOXFLOW_FUZZ_TARGETS workspace calibration nifti nrrd mrc dat tiff nanovdb image)
set(VOXFLOW_FUZZ_READER_LIBS)
set(VOXFLOW_FUZZ_DEFINITIONS)
# The optional modules' readers, linked in (a fuzz binary does not load run-time modules).
if(VOXFLOW_HAVE_VTK)
  add_library(voxflow_fuzz_vtk_readers STATIC ${PROJECT_SOURCE_DIR}/modules/vtk/src/image_data.cpp
              ${PROJECT_SOURCE_DIR}/modules/vtk/src/readers.cpp
              ${PROJECT_SOURCE_DIR}/modules/vtk/src/vti_reader.cpp)
  target_include_directories(voxflow_fuzz_vtk_readers PUBLIC ${PROJECT_SOURCE_DIR}/modules/vtk/include)
  target_link_libraries(voxflow_fuzz_vtk_readers PUBLIC voxflow::core voxflow::io VTK::CommonCore
                        VTK::CommonDataModel VTK::CommonExecutionModel VTK::IOImage VTK::IOLegacy
                        VTK::IOXML)
  list(APPEND VOXFLOW_FUZZ_TARGETS vti metaimage)
  list(APPEND VOXFLOW_FUZZ_READER_LIBS voxflow_fuzz_vtk_readers)
  list(APPEND VOXFLOW_FUZZ_DEFINITIONS VOXFLOW_FUZZ_WITH_VTK=1)
endif()
if(VOXFLOW_HAVE_GDCM)
  list(APPEND VOXFLOW_FUZZ_TARGETS dicom)
  list(APPEND VOXFLOW_FUZZ_READER_LIBS voxflow::dicom)
  list(APPEND VOXFLOW_FUZZ_DEFINITIONS VOXFLOW_FUZZ_WITH_GDCM=1)
endif()
if(VOXFLOW_HAVE_OPENVDB)
  list(APPEND VOXFLOW_FUZZ_TARGETS openvdb)
  list(APPEND VOXFLOW_FUZZ_READER_LIBS voxflow::vdb)
  list(APPEND VOXFLOW_FUZZ_DEFINITIONS VOXFLOW_FUZZ_WITH_VDB=1)
endif()

set(VOXFLOW_FUZZ_BINARIES)
foreach(t IN LISTS VOXFLOW_FUZZ_TARGETS)
  add_executable(voxflow_fuzz_${t} fuzz_entry.cpp)
  target_compile_definitions(voxflow_fuzz_${t} PRIVATE VOXFLOW_FUZZ_TARGET="${t}"
                             ${VOXFLOW_FUZZ_DEFINITIONS})
  target_link_libraries(voxflow_fuzz_${t} PRIVATE voxflow_fuzz_inputs ${VOXFLOW_FUZZ_READER_LIBS})
  target_link_options(voxflow_fuzz_${t} PRIVATE -fsanitize=fuzzer)
  list(APPEND VOXFLOW_FUZZ_BINARIES voxflow_fuzz_${t})
endforeach()

add_executable(voxflow_fuzz_seeds write_seeds.cpp)
target_link_libraries(voxflow_fuzz_seeds PRIVATE voxflow_fuzz_inputs)

add_custom_target(voxflow_fuzz DEPENDS ${VOXFLOW_FUZZ_BINARIES} voxflow_fuzz_seeds)
file(WRITE ${PROJECT_BINARY_DIR}/fuzz-targets.txt "${VOXFLOW_FUZZ_TARGETS}")
