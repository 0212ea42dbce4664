#pragma once
// The shaders of glsl/, embedded at build time (cmake/embed_shaders.cmake).
#include <string_view>
#include <vector>

namespace voxflow::gl::detail {

struct EmbeddedShader {
  std::string_view path;  // relative to glsl/: "lib/raycasting.glsl"
  std::string_view text;
};

const std::vector<EmbeddedShader>& embeddedShaders();

}  // namespace voxflow::gl::detail
