#include "voxflow/gl/camera_uniforms.hpp"

#include <cmath>

namespace voxflow::gl {

void setCameraUniforms(const Program& program, const Camera& camera, double aspect) {
  const glm::dvec3 f = camera.forward();
  const glm::dvec3 r = glm::normalize(glm::cross(f, camera.up));
  const glm::dvec3 u = glm::cross(r, f);
  glm::dvec2 half;
  if (camera.projection == Projection::Perspective) {
    const double h = std::tan(0.5 * glm::radians(camera.fovY));
    half = {h * aspect, h};
  } else {
    const double h = 0.5 * camera.orthoHeight;
    half = {h * aspect, h};
  }
  const GLuint id = program.id();
  auto set3 = [&](const char* name, const glm::dvec3& v) {
    glProgramUniform3d(id, program.location(name), v.x, v.y, v.z);
  };
  set3("cameraPosition", camera.lookFrom);
  set3("cameraForward", f);
  set3("cameraRight", r);
  set3("cameraUp", u);
  glProgramUniform2d(id, program.location("cameraHalfExtent"), half.x, half.y);
  glProgramUniform2d(id, program.location("cameraShift"), camera.shift.x, camera.shift.y);
  program.set("cameraOrthographic", camera.projection == Projection::Orthographic ? 1 : 0);
  glProgramUniform1d(id, program.location("cameraNear"), camera.nearPlane);
  glProgramUniform1d(id, program.location("cameraFar"), camera.farPlane);
}

}  // namespace voxflow::gl
