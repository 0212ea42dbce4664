include(GoogleTest)
# Tests run from the source tree so workspaces and data resolve as a user's would.
file(GLOB VOXFLOW_TEST_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*/test_*.cpp)
list(FILTER VOXFLOW_TEST_SOURCES EXCLUDE REGEX "/(stiff|vtk|vdb|dicom)/")
# The fuzz targets' entry point too: the suite replays the seed corpus and tests/fuzz/regressions.
add_executable(voxflow_tests test_main.cpp fuzz/fuzz_inputs.cpp ${VOXFLOW_TEST_SOURCES})
target_include_directories(voxflow_tests PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(voxflow_tests PRIVATE voxflow_cli voxflow::runtime voxflow::processors voxflow::lookingglass GTest::gtest
                      ZLIB::ZLIB voxflow_warnings)
target_compile_definitions(voxflow_tests PRIVATE VOXFLOW_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
                           VOXFLOW_PROGRAM="$<TARGET_FILE:voxflow>"
                           VOXFLOW_HAVE_VTK=$<BOOL:${VOXFLOW_HAVE_VTK}>
                           VOXFLOW_HAVE_OPENVDB=$<BOOL:${VOXFLOW_HAVE_OPENVDB}>)
add_dependencies(voxflow_tests voxflow)
# The NanoVDB reader's tests write grids with NanoVDB's own tools (header-only, zlib for ZIP).
if(VOXFLOW_NANOVDB_INCLUDE)
  target_include_directories(voxflow_tests SYSTEM PRIVATE ${VOXFLOW_NANOVDB_INCLUDE})
  target_compile_definitions(voxflow_tests PRIVATE NANOVDB_USE_ZIP)
  target_link_libraries(voxflow_tests PRIVATE ZLIB::ZLIB)
endif()
gtest_discover_tests(voxflow_tests WORKING_DIRECTORY ${PROJECT_SOURCE_DIR} DISCOVERY_TIMEOUT 60
                     NO_PRETTY_VALUES)

# Regression renders of the shipped workspaces against regression/*.png (voxflow regress).
add_test(NAME regression.renders
         COMMAND voxflow regress -o ${CMAKE_BINARY_DIR}/regression-report -q
         WORKING_DIRECTORY ${PROJECT_SOURCE_DIR})
# Every shipped workspace at full size, the CPU reference among them: unoptimised sanitizer
# builds (the asan and debug presets) take many times longer than release.
if(CMAKE_BUILD_TYPE STREQUAL "Release")
  set_tests_properties(regression.renders PROPERTIES LABELS regression TIMEOUT 300)
else()
  set_tests_properties(regression.renders PROPERTIES LABELS regression TIMEOUT 2400)
endif()

# The stiff and extreme case suite, its own executable so ctest can label it (ctest -L stiff).
add_executable(voxflow_stiff_tests test_main.cpp stiff/test_stiff_cases.cpp)
target_include_directories(voxflow_stiff_tests PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(voxflow_stiff_tests PRIVATE voxflow_cli voxflow::processors GTest::gtest
                      voxflow_warnings)
target_compile_definitions(voxflow_stiff_tests PRIVATE VOXFLOW_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
gtest_discover_tests(voxflow_stiff_tests WORKING_DIRECTORY ${PROJECT_SOURCE_DIR}
                     DISCOVERY_TIMEOUT 60 NO_PRETTY_VALUES PROPERTIES LABELS stiff)

# The optional vtk module (built with VTK only).
if(VOXFLOW_HAVE_VTK)
  add_executable(voxflow_vtk_tests test_main.cpp vtk/test_vtk_module.cpp vtk/test_vti_reader.cpp)
  target_include_directories(voxflow_vtk_tests PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
  target_link_libraries(voxflow_vtk_tests PRIVATE voxflow::vtk voxflow::reference voxflow::processors ZLIB::ZLIB
                        VTK::IOImage VTK::IOLegacy VTK::IOXML VTK::FiltersSources VTK::RenderingOpenGL2
                        GTest::gtest voxflow_warnings)
  vtk_module_autoinit(TARGETS voxflow_vtk_tests MODULES VTK::RenderingOpenGL2)
  target_compile_definitions(voxflow_vtk_tests PRIVATE VOXFLOW_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
                             VOXFLOW_PROGRAM="$<TARGET_FILE:voxflow>"
                             VOXFLOW_VTK_EMBED="$<TARGET_FILE:vtk-embed>")
  add_dependencies(voxflow_vtk_tests voxflow voxflow_vtk_module vtk-embed)
  # The world-frame test reads a DICOM series through the program (the dicom module).
  if(VOXFLOW_HAVE_GDCM)
    add_dependencies(voxflow_vtk_tests voxflow_dicom_module)
  endif()
  gtest_discover_tests(voxflow_vtk_tests WORKING_DIRECTORY ${PROJECT_SOURCE_DIR}
                       DISCOVERY_TIMEOUT 60 NO_PRETTY_VALUES PROPERTIES LABELS vtk)
endif()

# The installed package from outside the tree (tests/consumer/run.sh): the C++ API and the VTK
# mapper built against `cmake --install`'s prefix, their images against the tree's. The VTK
# program is also built here, from the same source, as the tree's side of the comparison.
if(VOXFLOW_HAVE_VTK)
  add_executable(voxflow_consumer_vtk_mapper consumer/vtk_mapper.cpp)
  target_link_libraries(voxflow_consumer_vtk_mapper PRIVATE voxflow::vtk VTK::ImagingCore
                        VTK::FiltersModeling VTK::IOImage VTK::RenderingOpenGL2 voxflow_warnings)
  vtk_module_autoinit(TARGETS voxflow_consumer_vtk_mapper MODULES VTK::RenderingOpenGL2)
  add_test(NAME Consumer.TheInstalledPackageBuildsAndRendersAsTheTree
           COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/consumer/run.sh ${PROJECT_BINARY_DIR}
                   ${PROJECT_BINARY_DIR}/consumer-test)
  set_tests_properties(Consumer.TheInstalledPackageBuildsAndRendersAsTheTree PROPERTIES
                       LABELS consumer TIMEOUT 900)
endif()

# The optional dicom module (built with GDCM only).
if(VOXFLOW_HAVE_GDCM)
  add_executable(voxflow_dicom_tests dicom/test_dicom_reader.cpp)
  target_include_directories(voxflow_dicom_tests PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
  target_include_directories(voxflow_dicom_tests SYSTEM PRIVATE ${GDCM_INCLUDE_DIRS})
  target_link_libraries(voxflow_dicom_tests PRIVATE voxflow::dicom gdcmMSFF GTest::gtest_main
                        voxflow_warnings)
  target_compile_definitions(voxflow_dicom_tests PRIVATE VOXFLOW_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
  gtest_discover_tests(voxflow_dicom_tests WORKING_DIRECTORY ${PROJECT_SOURCE_DIR}
                       DISCOVERY_TIMEOUT 60 NO_PRETTY_VALUES PROPERTIES LABELS dicom)
endif()

# The optional vdb module (built with OpenVDB only).
if(VOXFLOW_HAVE_OPENVDB)
  add_executable(voxflow_vdb_tests vdb/test_openvdb_reader.cpp)
  target_include_directories(voxflow_vdb_tests PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
  target_link_libraries(voxflow_vdb_tests PRIVATE voxflow::vdb OpenVDB::openvdb GTest::gtest_main
                        voxflow_warnings)
  target_compile_definitions(voxflow_vdb_tests PRIVATE VOXFLOW_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
                             VOXFLOW_PROGRAM="$<TARGET_FILE:voxflow>")
  add_dependencies(voxflow_vdb_tests voxflow voxflow_vdb_module)
  gtest_discover_tests(voxflow_vdb_tests WORKING_DIRECTORY ${PROJECT_SOURCE_DIR}
                       DISCOVERY_TIMEOUT 60 NO_PRETTY_VALUES PROPERTIES LABELS vdb)
endif()

# The Python package (python/, docs/python.md): pytest over the build tree's package, one test
# per file, against the CLI of the same build.
if(VOXFLOW_HAVE_PYTHON)
  file(GLOB VOXFLOW_PYTHON_TESTS CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/python/test_*.py)
  foreach(test_file ${VOXFLOW_PYTHON_TESTS})
    get_filename_component(test_name ${test_file} NAME_WE)
    add_test(NAME Python.${test_name}
             COMMAND ${Python_EXECUTABLE} -m pytest -q -p no:cacheprovider ${test_file}
             WORKING_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR})
    set_tests_properties(Python.${test_name} PROPERTIES LABELS python TIMEOUT 600
      ENVIRONMENT "PYTHONPATH=${PROJECT_BINARY_DIR}/python;VOXFLOW_CLI=$<TARGET_FILE:voxflow>;VOXFLOW_GL=")
  endforeach()
endif()

# voxflow-mpi over 1 to 4 ranks against one process, and a failing rank (built with MPI only).
if(VOXFLOW_HAVE_MPI)
  find_program(VOXFLOW_MPIRUN NAMES mpirun mpiexec)
  if(VOXFLOW_MPIRUN)
    add_test(NAME Distributed.MpiRanksRenderTheOneProcessPicture
             COMMAND ${CMAKE_COMMAND} -E env MPIRUN=${VOXFLOW_MPIRUN}
                     ${CMAKE_CURRENT_SOURCE_DIR}/distributed/mpi_run.sh $<TARGET_FILE:voxflow>
                     $<TARGET_FILE:voxflow-mpi> ${CMAKE_BINARY_DIR}/mpi-run
             WORKING_DIRECTORY ${PROJECT_SOURCE_DIR})
    set_tests_properties(Distributed.MpiRanksRenderTheOneProcessPicture PROPERTIES
                         LABELS mpi TIMEOUT 600)
  endif()
endif()
