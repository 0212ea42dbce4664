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
  program.set("cameraPosition", glm::vec3(camera.lookFrom));
  program.set("cameraForward", glm::vec3(f));
  program.set("cameraRight", glm::vec3(r));
  program.set("cameraUp", glm::vec3(u));
  program.set("cameraHalfExtent", glm::vec2(half));
  program.set("cameraOrthographic", camera.projection == Projection::Orthographic ? 1 : 0);
  program.set("cameraNear", static_cast<float>(camera.nearPlane));
  program.set("cameraFar", static_cast<float>(camera.farPlane));
}

}  // namespace voxflow::gl
