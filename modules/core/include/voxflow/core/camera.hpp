#pragma once
// Perspective or orthographic camera (docs/conventions.md §2). Rays start at the eye (perspective)
// or on the near plane (orthographic); that start is the origin of the global sample phase
// (docs/conventions.md §5).
#include <glm/glm.hpp>

namespace voxflow {

enum class Projection { Perspective, Orthographic };
// How a camera is placed: by lookFrom/lookTo, or relative to the volume it shows (`fit:
// volume`, like VTK's ResetCamera), resolved by the entry/exit-point processors.
enum class CameraFit { None, Volume };

struct Camera {
  Projection projection = Projection::Perspective;
  glm::dvec3 lookFrom{0.0, 0.0, 3.0};
  glm::dvec3 lookTo{0.0, 0.0, 0.0};
  glm::dvec3 up{0.0, 1.0, 0.0};
  double fovY = 38.0;        // degrees, perspective only
  double orthoHeight = 1.5;  // world-space height of the view, orthographic only
  double nearPlane = 0.01;
  double farPlane = 100.0;
  // Off-axis lens shift (perspective only): the view window's centre moves by shift.x * the
  // distance along `right` and shift.y along `up` per unit distance along the view direction,
  // so the frustum is sheared, not rotated. Light-field views use it to share one focal-plane
  // window (docs/conventions.md §5); 0 is an ordinary symmetric frustum.
  glm::dvec2 shift{0.0, 0.0};

  // Placement relative to the volume (fit == Volume): the camera looks along `viewDirection`
  // turned by `azimuth` degrees about `up` and then `elevation` degrees about the right axis
  // (VTK's Azimuth and Elevation), at the centre of the volume's bounding sphere, from
  // `distance` sphere radii (0: the distance at which the sphere just fills the view). near and
  // far enclose the sphere; lookFrom, lookTo, near and far are then derived, not read.
  CameraFit fit = CameraFit::None;
  glm::dvec3 viewDirection{0.0, 0.0, -1.0};
  double azimuth = 0.0;
  double elevation = 0.0;
  double distance = 0.0;

  // A camera framing a volume: the default of the entry/exit-point processors.
  static Camera fitVolume();

  bool operator==(const Camera&) const = default;

  // This camera with a volume placement resolved for a bounding sphere (`centre`, `radius`)
  // and the image aspect (width / height); a camera with fit == None is returned unchanged.
  Camera placedAround(const glm::dvec3& centre, double radius, double aspect) const;

  // Throws voxflow::Error for a degenerate camera (lookFrom == lookTo, up parallel to the view
  // direction, fov outside (0,180), near <= 0 or far <= near, non-finite values, a shift on an
  // orthographic camera).
  void validate() const;

  glm::dmat4 viewMatrix() const;
  glm::dmat4 projectionMatrix(double aspect) const;
  glm::dvec3 forward() const { return glm::normalize(lookTo - lookFrom); }

  // The ray through normalised device coordinates (x, y in [-1,1]); `origin` is where the
  // sample phase starts, `direction` is unit length in world space.
  struct Ray {
    glm::dvec3 origin;
    glm::dvec3 direction;
    double tNear;  // distance along the ray to the near plane (0 for orthographic)
    double tFar;   // distance along the ray to the far plane
  };
  Ray ray(double ndcX, double ndcY, double aspect) const;
};

}  // namespace voxflow
