# The Python package `voxflow` (docs/python.md): the nanobind extension `voxflow._voxflow` over
# voxflow::runtime, and the pure-Python API in python/voxflow. The build tree holds a working
# package in ${PROJECT_BINARY_DIR}/python (the tests import it from there); `pip install .`
# (pyproject.toml, scikit-build-core) installs the `python` component into site-packages.
set(VOXFLOW_PYTHON_BUILD_DIR ${PROJECT_BINARY_DIR}/python/voxflow)

nanobind_add_module(_voxflow NB_STATIC NOMINSIZE src/voxflow_python.cpp)
target_link_libraries(_voxflow PRIVATE voxflow::runtime voxflow_warnings)
# nanobind's headers are not warning-clean under voxflow's warnings (-Wshadow, -Wpedantic).
set_target_properties(nanobind-static PROPERTIES SYSTEM ON)
set_target_properties(_voxflow PROPERTIES LIBRARY_OUTPUT_DIRECTORY ${VOXFLOW_PYTHON_BUILD_DIR})

# The pure-Python files, copied next to the extension (CMake re-copies them when they change).
file(GLOB VOXFLOW_PYTHON_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/voxflow/*.py
     ${CMAKE_CURRENT_SOURCE_DIR}/voxflow/py.typed)
foreach(f ${VOXFLOW_PYTHON_SOURCES})
  get_filename_component(name ${f} NAME)
  configure_file(${f} ${VOXFLOW_PYTHON_BUILD_DIR}/${name} COPYONLY)
endforeach()

# Type stubs: nanobind's stubgen for the extension, python/generate_stubs.py for the processor
# classes (made from the registry at import).
nanobind_add_stub(_voxflow_stub MODULE voxflow._voxflow
                  OUTPUT ${VOXFLOW_PYTHON_BUILD_DIR}/_voxflow.pyi
                  PYTHON_PATH ${PROJECT_BINARY_DIR}/python DEPENDS _voxflow)
add_custom_command(OUTPUT ${VOXFLOW_PYTHON_BUILD_DIR}/_processors.pyi
  COMMAND ${CMAKE_COMMAND} -E env PYTHONPATH=${PROJECT_BINARY_DIR}/python VOXFLOW_MODULE_PATH=${PROJECT_BINARY_DIR}/modules
          ${Python_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/generate_stubs.py ${VOXFLOW_PYTHON_BUILD_DIR}/_processors.pyi
  DEPENDS _voxflow ${CMAKE_CURRENT_SOURCE_DIR}/generate_stubs.py ${VOXFLOW_PYTHON_SOURCES}
  COMMENT "Python stubs of the processor classes")
add_custom_target(_voxflow_processor_stubs ALL DEPENDS ${VOXFLOW_PYTHON_BUILD_DIR}/_processors.pyi)

# The package as pip builds it: the extension, its stubs and the optional modules.
add_custom_target(voxflow_python_package DEPENDS _voxflow _voxflow_stub _voxflow_processor_stubs)
set(VOXFLOW_PYTHON_MODULES)
foreach(m voxflow_vtk_module voxflow_dicom_module voxflow_vdb_module)
  if(TARGET ${m})
    list(APPEND VOXFLOW_PYTHON_MODULES ${m})
    add_dependencies(voxflow_python_package ${m})
  endif()
endforeach()

if(SKBUILD)
  set(VOXFLOW_PYTHON_INSTALL_DIR voxflow)  # relative to scikit-build-core's platlib folder
else()
  set(VOXFLOW_PYTHON_INSTALL_DIR
      ${CMAKE_INSTALL_LIBDIR}/python${Python_VERSION_MAJOR}.${Python_VERSION_MINOR}/site-packages/voxflow)
endif()
install(TARGETS _voxflow ${VOXFLOW_PYTHON_MODULES}
        LIBRARY DESTINATION ${VOXFLOW_PYTHON_INSTALL_DIR} COMPONENT python)
install(FILES ${VOXFLOW_PYTHON_SOURCES} ${VOXFLOW_PYTHON_BUILD_DIR}/_voxflow.pyi
              ${VOXFLOW_PYTHON_BUILD_DIR}/_processors.pyi
        DESTINATION ${VOXFLOW_PYTHON_INSTALL_DIR} COMPONENT python)
