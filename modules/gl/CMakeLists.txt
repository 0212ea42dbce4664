# The GL 4.5 core loader is generated at build time by Debian's glad 2 (python3-glad), from the
# API registry that package ships, and driven at run time by the backend's GetProcAddress.
set(GLAD_OUT ${CMAKE_CURRENT_BINARY_DIR}/glad)
add_custom_command(
  OUTPUT ${GLAD_OUT}/src/gl.c ${GLAD_OUT}/include/glad/gl.h
  # A clean Python environment: pip's isolated build environment (pip install .) hides the
  # system's packages, glad among them, through PYTHONPATH.
  COMMAND ${CMAKE_COMMAND} -E env --unset=PYTHONPATH --unset=PYTHONNOUSERSITE --unset=PYTHONHOME
          ${VOXFLOW_GLAD_PYTHON} -m glad --quiet --reproducible --api gl:core=4.5 --extensions ""
          --out-path ${GLAD_OUT} c
  COMMENT "Generating the OpenGL 4.5 core loader with glad"
  VERBATIM)
# Static or shared as the other libraries: one copy of the loader's function pointers per process.
add_library(voxflow_glad ${GLAD_OUT}/src/gl.c)
target_include_directories(voxflow_glad SYSTEM PUBLIC $<BUILD_INTERFACE:${GLAD_OUT}/include>
                           $<INSTALL_INTERFACE:include>)
set_target_properties(voxflow_glad PROPERTIES POSITION_INDEPENDENT_CODE ON)

# The shaders travel inside the library: glsl/ becomes one generated source at build time
# (rewritten only when a shader changes). $VOXFLOW_GLSL_DIR overrides it at run time.
file(GLOB_RECURSE VOXFLOW_GLSL_FILES CONFIGURE_DEPENDS ${PROJECT_SOURCE_DIR}/glsl/*.glsl
     ${PROJECT_SOURCE_DIR}/glsl/*.comp ${PROJECT_SOURCE_DIR}/glsl/*.vert
     ${PROJECT_SOURCE_DIR}/glsl/*.frag)
set(VOXFLOW_EMBEDDED_SHADERS ${CMAKE_CURRENT_BINARY_DIR}/embedded_shaders.cpp)
add_custom_command(
  OUTPUT ${VOXFLOW_EMBEDDED_SHADERS}
  COMMAND ${CMAKE_COMMAND} -DGLSL_DIR=${PROJECT_SOURCE_DIR}/glsl -DOUT=${VOXFLOW_EMBEDDED_SHADERS}
          -P ${PROJECT_SOURCE_DIR}/cmake/embed_shaders.cmake
  DEPENDS ${VOXFLOW_GLSL_FILES} ${PROJECT_SOURCE_DIR}/cmake/embed_shaders.cmake
  COMMENT "Embedding the shaders of glsl/"
  VERBATIM)

add_library(voxflow_gl
  src/context.cpp src/context_egl.cpp src/context_osmesa.cpp src/shader.cpp src/objects.cpp
  src/volume_texture.cpp src/image_texture.cpp src/camera_uniforms.cpp src/state_guard.cpp
  src/brick_pool.cpp src/entry_exit.cpp ${VOXFLOW_EMBEDDED_SHADERS})
add_library(voxflow::gl ALIAS voxflow_gl)
target_include_directories(voxflow_gl PUBLIC $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
                           $<INSTALL_INTERFACE:include>)
target_link_libraries(voxflow_gl PUBLIC voxflow::core voxflow::ess voxflow_glad PRIVATE TBB::tbb voxflow_warnings ${CMAKE_DL_LIBS})
target_include_directories(voxflow_gl PRIVATE src)
