#include "voxflow/core/camera.hpp"

#include <cmath>
#include <string>

#include <glm/gtc/matrix_transform.hpp>

#include "voxflow/core/error.hpp"

namespace voxflow {

namespace {
bool finite(const glm::dvec3& v) {
  return std::isfinite(v.x) && std::isfinite(v.y) && std::isfinite(v.z);
}
}  // namespace

Camera Camera::fitVolume() {
  Camera c;
  c.fit = CameraFit::Volume;
  return c;
}

namespace {
// `v` turned by `degrees` about the unit `axis` (Rodrigues).
glm::dvec3 turned(const glm::dvec3& v, const glm::dvec3& axis, double degrees) {
  const double a = glm::radians(degrees);
  return v * std::cos(a) + glm::cross(axis, v) * std::sin(a) +
         axis * glm::dot(axis, v) * (1.0 - std::cos(a));
}
}  // namespace

Camera Camera::placedAround(const glm::dvec3& centre, double radius, double aspect) const {
  if (fit == CameraFit::None) return *this;
  validate();
  if (!(radius > 0.0) || !std::isfinite(radius) || !finite(centre)) {
    throw Error("the volume to fit the camera to has no extent");
  }
  Camera c = *this;
  c.fit = CameraFit::None;
  glm::dvec3 d = glm::normalize(viewDirection);
  glm::dvec3 u = glm::normalize(up);
  d = turned(d, u, azimuth);
  glm::dvec3 right = glm::normalize(glm::cross(d, u));
  d = turned(d, right, elevation);
  u = glm::normalize(glm::cross(right, d));  // up stays orthogonal, also past 90 degrees
  // The sphere fills the narrower of the two fields of view, with a 5% margin.
  double half = glm::radians(fovY) / 2.0;
  if (aspect < 1.0) half = std::atan(std::tan(half) * aspect);
  const double fitted = projection == Projection::Perspective ? 1.05 / std::sin(half) : 3.0;
  const double dist = (distance > 0.0 ? distance : fitted) * radius;
  c.lookTo = centre;
  c.lookFrom = centre - d * dist;
  c.up = u;
  c.nearPlane = std::max(dist - 1.01 * radius, dist * 1e-4);
  c.farPlane = dist + 1.01 * radius;
  if (projection == Projection::Orthographic) {
    c.orthoHeight = 2.1 * radius / std::min(1.0, aspect);
  }
  c.validate();
  return c;
}

void Camera::validate() const {
  if (!finite(lookFrom) || !finite(lookTo) || !finite(up) || !finite(viewDirection)) {
    throw Error("camera vectors must be finite");
  }
  const glm::dvec3 d = fit == CameraFit::Volume ? viewDirection : lookTo - lookFrom;
  if (glm::length(d) <= 1e-12) {
    throw Error(fit == CameraFit::Volume ? "camera viewDirection is zero"
                                         : "camera lookFrom and lookTo coincide");
  }
  if (glm::length(glm::cross(glm::normalize(d), up)) <= 1e-9) {
    throw Error("camera up vector is zero or parallel to the view direction");
  }
  if (fit == CameraFit::Volume && (!std::isfinite(azimuth) || !std::isfinite(elevation) ||
                                   !(distance >= 0.0) || !std::isfinite(distance))) {
    throw Error("camera azimuth and elevation must be finite and distance at least 0 (0: fit)");
  }
  if (projection == Projection::Perspective && !(fovY > 0.0 && fovY < 180.0)) {
    throw Error("camera fovY must lie in (0, 180) degrees, got " + std::to_string(fovY));
  }
  if (projection == Projection::Orthographic &&
      !(orthoHeight > 0.0 && std::isfinite(orthoHeight))) {
    throw Error("camera orthoHeight must be positive, got " + std::to_string(orthoHeight));
  }
  if (!std::isfinite(shift.x) || !std::isfinite(shift.y))
    throw Error("camera shift must be finite");
  if (projection == Projection::Orthographic && shift != glm::dvec2(0.0)) {
    throw Error("camera shift applies to perspective cameras only");
  }
  if (!(nearPlane > 0.0) || !(farPlane > nearPlane) || !std::isfinite(farPlane)) {
    throw Error("camera needs 0 < near < far, got near " + std::to_string(nearPlane) + ", far " +
                std::to_string(farPlane));
  }
}

glm::dmat4 Camera::viewMatrix() const {
  return glm::lookAt(lookFrom, lookTo, up);
}

glm::dmat4 Camera::projectionMatrix(double aspect) const {
  if (projection == Projection::Perspective) {
    // The off-axis frustum through the near plane's window, shifted by `shift`.
    const double h = std::tan(0.5 * glm::radians(fovY));
    const double n = nearPlane;
    return glm::frustum(n * (shift.x - h * aspect), n * (shift.x + h * aspect), n * (shift.y - h),
                        n * (shift.y + h), n, farPlane);
  }
  const double h = 0.5 * orthoHeight;
  return glm::ortho(-h * aspect, h * aspect, -h, h, nearPlane, farPlane);
}

Camera::Ray Camera::ray(double ndcX, double ndcY, double aspect) const {
  const glm::dvec3 f = forward();
  const glm::dvec3 r = glm::normalize(glm::cross(f, up));
  const glm::dvec3 u = glm::cross(r, f);
  Ray out;
  if (projection == Projection::Perspective) {
    const double h = std::tan(0.5 * glm::radians(fovY));
    const glm::dvec3 d = f + r * (ndcX * h * aspect + shift.x) + u * (ndcY * h + shift.y);
    out.origin = lookFrom;
    out.direction = glm::normalize(d);
    const double cosAngle = glm::dot(out.direction, f);
    out.tNear = nearPlane / cosAngle;
    out.tFar = farPlane / cosAngle;
  } else {
    const double h = 0.5 * orthoHeight;
    out.origin = lookFrom + r * (ndcX * h * aspect) + u * (ndcY * h) + f * nearPlane;
    out.direction = f;
    out.tNear = 0.0;
    out.tFar = farPlane - nearPlane;
  }
  return out;
}

}  // namespace voxflow
