#include "voxflow/core/light_field_camera.hpp"

#include <cmath>

#include "voxflow/core/error.hpp"

namespace voxflow {

void LightFieldCamera::validate() const {
  if (cols < 1 || rows < 1 || cols > 256 || rows > 256) {
    throw Error("light-field camera needs 1 to 256 columns and rows, got " + std::to_string(cols) +
                " x " + std::to_string(rows));
  }
  if (centre.projection != Projection::Perspective) {
    throw Error("a light-field camera's centre view must be perspective");
  }
  if (centre.shift != glm::dvec2(0.0)) {
    throw Error(
        "a light-field camera's centre view must not be shifted (the views' shifts are "
        "derived)");
  }
  centre.validate();
  if (!(focalDistance >= 0.0) || !std::isfinite(focalDistance)) {
    throw Error("light-field focalDistance must be >= 0 (0: the distance to lookTo), got " +
                std::to_string(focalDistance));
  }
  if (spread == ViewSpread::Baseline && !(baseline >= 0.0 && std::isfinite(baseline))) {
    throw Error("light-field baseline must be >= 0 and finite, got " + std::to_string(baseline));
  }
  if (spread == ViewSpread::ViewCone && !(viewCone >= 0.0 && viewCone < 180.0)) {
    throw Error("light-field viewCone must lie in [0, 180) degrees, got " +
                std::to_string(viewCone));
  }
}

double LightFieldCamera::focalPlaneDistance() const {
  return focalDistance > 0.0 ? focalDistance : glm::length(centre.lookTo - centre.lookFrom);
}

double LightFieldCamera::baselineWorld() const {
  if (spread == ViewSpread::Baseline) return baseline;
  return 2.0 * focalPlaneDistance() * std::tan(0.5 * glm::radians(viewCone));
}

glm::dvec2 LightFieldCamera::eyeOffset(int v) const {
  const double b = baselineWorld();
  const double d = focalPlaneDistance();
  // The offset of index i among n: evenly along the baseline, or evenly in the angle the eyes
  // make at the focal point (the outermost eyes are the same either way).
  auto along = [&](int i, int n) {
    if (n <= 1) return 0.0;
    const double t = static_cast<double>(i) / (n - 1) - 0.5;  // in [-0.5, 0.5]
    if (eyeSpacing == EyeSpacing::Baseline) return t * b;
    return d * std::tan(2.0 * t * std::atan(0.5 * b / d));
  };
  if (parallax == Parallax::Horizontal) return {along(v, viewCount()), 0.0};
  return {along(v % cols, cols), along(v / cols, rows)};
}

Camera LightFieldCamera::view(int v) const {
  if (v < 0 || v >= viewCount()) {
    throw Error("view " + std::to_string(v) + " of a " + std::to_string(cols) + " x " +
                std::to_string(rows) + " light field");
  }
  const glm::dvec3 f = centre.forward();
  const glm::dvec3 r = glm::normalize(glm::cross(f, centre.up));
  const glm::dvec3 u = glm::cross(r, f);
  const glm::dvec2 o = eyeOffset(v);
  const glm::dvec3 move = r * o.x + u * o.y;
  Camera c = centre;
  c.lookFrom += move;
  c.lookTo += move;
  // The shared window's centre, the focal point, seen from the moved eye.
  const double d = focalPlaneDistance();
  c.shift = {-o.x / d, -o.y / d};
  return c;
}

Parallax parallaxFromString(const std::string& s) {
  if (s == "horizontal") return Parallax::Horizontal;
  if (s == "full") return Parallax::Full;
  throw Error("parallax '" + s + "' is not horizontal or full");
}

ViewSpread viewSpreadFromString(const std::string& s) {
  if (s == "baseline") return ViewSpread::Baseline;
  if (s == "viewCone") return ViewSpread::ViewCone;
  throw Error("spread '" + s + "' is not baseline or viewCone");
}

EyeSpacing eyeSpacingFromString(const std::string& s) {
  if (s == "angle") return EyeSpacing::Angle;
  if (s == "baseline") return EyeSpacing::Baseline;
  throw Error("eyeSpacing '" + s + "' is not angle or baseline");
}

}  // namespace voxflow
