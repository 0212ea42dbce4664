#pragma once
// The generated GL 4.5 core loader; include this instead of any system GL header.
#include <glad/gl.h>

#include <string>

namespace voxflow::gl {

// Throws a Backend-kind voxflow::Error naming `what` when glGetError reports an error
// (GL_OUT_OF_MEMORY included).
void checkError(const std::string& what);

}  // namespace voxflow::gl
