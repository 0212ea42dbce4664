# `cmake --install` (docs/cpp-api.md): the libraries, their public headers, the `voxflow` program,
# the run-time modules, apps/vtk-embed, a CMake package (find_package(voxflow CONFIG COMPONENTS
# core vtk dicom vdb): imported targets voxflow::core, voxflow::runtime, voxflow::vtk, ...) and a
# pkg-config file for the core. Shaders are inside the gl library, so nothing else travels.
include(CMakePackageConfigHelpers)

set(VOXFLOW_CMAKE_DIR ${CMAKE_INSTALL_LIBDIR}/cmake/voxflow)
set(VOXFLOW_MODULE_INSTALL_DIR ${CMAKE_INSTALL_LIBDIR}/voxflow)

# voxflow_X is exported as voxflow::X.
function(voxflow_export set_name)
  foreach(t IN LISTS ARGN)
    string(REGEX REPLACE "^voxflow_" "" name ${t})
    set_target_properties(${t} PROPERTIES EXPORT_NAME ${name})
    get_target_property(type ${t} TYPE)
    if(type STREQUAL "SHARED_LIBRARY")
      # 0.x: the ABI may change with each minor version.
      set_target_properties(${t} PROPERTIES VERSION ${PROJECT_VERSION}
                            SOVERSION ${PROJECT_VERSION_MAJOR}.${PROJECT_VERSION_MINOR})
    endif()
  endforeach()
  install(TARGETS ${ARGN} EXPORT ${set_name}
          ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR}
          LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR}
          RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR}
          INCLUDES DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})
  install(EXPORT ${set_name} NAMESPACE voxflow:: DESTINATION ${VOXFLOW_CMAKE_DIR})
endfunction()

voxflow_export(voxflowTargets voxflow_warnings voxflow_core voxflow_distributed voxflow_ess voxflow_glad voxflow_gl
               voxflow_io voxflow_reference voxflow_raycasting voxflow_lightfield voxflow_bvh
               voxflow_lookingglass voxflow_processors voxflow_runtime)
foreach(m core ess gl io reference raycasting lightfield bvh lookingglass)
  install(DIRECTORY ${PROJECT_SOURCE_DIR}/modules/${m}/include/ DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})
endforeach()
# The MPI transport is a program's part (voxflow-mpi), not the package's.
install(DIRECTORY ${PROJECT_SOURCE_DIR}/modules/distributed/include/ DESTINATION ${CMAKE_INSTALL_INCLUDEDIR}
        PATTERN "mpi_render.hpp" EXCLUDE)
if(VOXFLOW_HAVE_MPI)
  install(TARGETS voxflow-mpi RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
endif()
install(DIRECTORY ${PROJECT_SOURCE_DIR}/runtime/include/ DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})
install(FILES ${PROJECT_BINARY_DIR}/modules/core/generated/voxflow/core/version.hpp
        DESTINATION ${CMAKE_INSTALL_INCLUDEDIR}/voxflow/core)
install(DIRECTORY ${PROJECT_BINARY_DIR}/modules/gl/glad/include/ DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})
install(DIRECTORY ${PROJECT_SOURCE_DIR}/processors/ DESTINATION ${CMAKE_INSTALL_INCLUDEDIR}/voxflow/processors
        FILES_MATCHING PATTERN "*.hpp")
install(TARGETS voxflow RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})

# An optional component: its exported targets, their headers and its run-time module.
set(VOXFLOW_COMPONENTS core)
function(voxflow_install_component component set_name module)
  cmake_parse_arguments(C "" "" "TARGETS;HEADERS" ${ARGN})
  voxflow_export(${set_name} ${C_TARGETS})
  foreach(dir IN LISTS C_HEADERS)
    install(DIRECTORY ${PROJECT_SOURCE_DIR}/${dir}/include/ DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})
  endforeach()
  install(TARGETS ${module} LIBRARY DESTINATION ${VOXFLOW_MODULE_INSTALL_DIR})
  set(VOXFLOW_COMPONENTS ${VOXFLOW_COMPONENTS} ${component} PARENT_SCOPE)
endfunction()
if(VOXFLOW_HAVE_VTK)
  voxflow_install_component(vtk voxflowVtkTargets voxflow_vtk_module
                            TARGETS voxflow_vtk_io voxflow_vtk HEADERS modules/vtk integrations/vtk)
  install(TARGETS vtk-embed RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
endif()
if(VOXFLOW_HAVE_GDCM)
  voxflow_install_component(dicom voxflowDicomTargets voxflow_dicom_module
                            TARGETS voxflow_dicom HEADERS modules/dicom)
endif()
if(VOXFLOW_HAVE_OPENVDB)
  voxflow_install_component(vdb voxflowVdbTargets voxflow_vdb_module
                            TARGETS voxflow_vdb HEADERS modules/vdb)
endif()

configure_package_config_file(${PROJECT_SOURCE_DIR}/cmake/voxflowConfig.cmake.in
                              ${PROJECT_BINARY_DIR}/voxflowConfig.cmake
                              INSTALL_DESTINATION ${VOXFLOW_CMAKE_DIR})
# 0.x: a new minor version may change the API.
write_basic_package_version_file(${PROJECT_BINARY_DIR}/voxflowConfigVersion.cmake
                                 COMPATIBILITY SameMinorVersion)
install(FILES ${PROJECT_BINARY_DIR}/voxflowConfig.cmake ${PROJECT_BINARY_DIR}/voxflowConfigVersion.cmake
        DESTINATION ${VOXFLOW_CMAKE_DIR})
configure_file(${PROJECT_SOURCE_DIR}/cmake/voxflow-core.pc.in ${PROJECT_BINARY_DIR}/voxflow-core.pc @ONLY)
install(FILES ${PROJECT_BINARY_DIR}/voxflow-core.pc DESTINATION ${CMAKE_INSTALL_LIBDIR}/pkgconfig)
