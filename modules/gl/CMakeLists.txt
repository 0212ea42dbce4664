# The GL 4.5 core loader is generated at build time by Debian's glad 2 (python3-glad), from the
# API registry that package ships, and driven at run time by the backend's GetProcAddress.
set(GLAD_OUT ${CMAKE_CURRENT_BINARY_DIR}/glad)
add_custom_command(
  OUTPUT ${GLAD_OUT}/src/gl.c ${GLAD_OUT}/include/glad/gl.h
  COMMAND ${VOXFLOW_GLAD_PYTHON} -m glad --quiet --reproducible --api gl:core=4.5 --extensions ""
          --out-path ${GLAD_OUT} c
  COMMENT "Generating the OpenGL 4.5 core loader with glad"
  VERBATIM)
add_library(voxflow_glad STATIC ${GLAD_OUT}/src/gl.c)
target_include_directories(voxflow_glad SYSTEM PUBLIC ${GLAD_OUT}/include)
set_target_properties(voxflow_glad PROPERTIES POSITION_INDEPENDENT_CODE ON)

add_library(voxflow_gl
  src/context.cpp src/context_egl.cpp src/context_osmesa.cpp src/shader.cpp src/objects.cpp
  src/volume_texture.cpp src/image_texture.cpp src/camera_uniforms.cpp src/state_guard.cpp
  src/brick_pool.cpp src/entry_exit.cpp)
add_library(voxflow::gl ALIAS voxflow_gl)
target_include_directories(voxflow_gl PUBLIC include)
target_link_libraries(voxflow_gl PUBLIC voxflow::core voxflow::ess voxflow_glad PRIVATE TBB::tbb voxflow_warnings ${CMAKE_DL_LIBS})
target_compile_definitions(voxflow_gl PRIVATE VOXFLOW_GLSL_DIR="${VOXFLOW_GLSL_DIR}")
