# Writes OUT: every file under GLSL_DIR (*.glsl, *.comp, *.vert, *.frag) as a C++ raw string, so
# the built libraries carry their shaders (docs/design-decisions.md, "Shaders are embedded").
# Run as `cmake -DGLSL_DIR=... -DOUT=... -P embed_shaders.cmake`.
file(GLOB_RECURSE files RELATIVE "${GLSL_DIR}" "${GLSL_DIR}/*.glsl" "${GLSL_DIR}/*.comp"
     "${GLSL_DIR}/*.vert" "${GLSL_DIR}/*.frag")
list(SORT files)
set(body "")
foreach(f IN LISTS files)
  file(READ "${GLSL_DIR}/${f}" text)
  string(FIND "${text}" ")voxflow_glsl\"" clash)
  if(NOT clash EQUAL -1)
    message(FATAL_ERROR "${f} contains the raw-string delimiter )voxflow_glsl\"")
  endif()
  string(APPEND body "    {\"${f}\", R\"voxflow_glsl(${text})voxflow_glsl\"},\n")
endforeach()
set(content "// Generated from glsl/ by cmake/embed_shaders.cmake at build time: do not edit.
#include \"embedded_shaders.hpp\"

namespace voxflow::gl::detail {

const std::vector<EmbeddedShader>& embeddedShaders() {
  static const std::vector<EmbeddedShader> files = {
${body}  };
  return files;
}

}  // namespace voxflow::gl::detail
")
# Rewrite only when the content changes, so an unchanged glsl/ recompiles nothing.
if(EXISTS "${OUT}")
  file(READ "${OUT}" old)
  if(old STREQUAL content)
    return()
  endif()
endif()
file(WRITE "${OUT}" "${content}")
