#pragma once
// Sets the uniforms of glsl/lib/camera_ray.glsl, so GPU rays match voxflow::Camera::ray.
#include "voxflow/core/camera.hpp"
#include "voxflow/gl/shader.hpp"

namespace voxflow::gl {

void setCameraUniforms(const Program& program, const Camera& camera, double aspect);

}  // namespace voxflow::gl
