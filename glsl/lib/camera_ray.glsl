// Camera rays, computed exactly as voxflow::Camera::ray does on the CPU, in double precision so
// that far cameras (1e6 volume diagonals away) still hit the right voxels: perspective rays start
// at the eye, orthographic rays on the near plane; that start is where the global sample phase
// t = 0 lies (docs/conventions.md §5). Uniforms are set by voxflow::gl::setCameraUniforms.
uniform dvec3 cameraPosition;
uniform dvec3 cameraForward;
uniform dvec3 cameraRight;
uniform dvec3 cameraUp;
uniform dvec2 cameraHalfExtent;  // perspective: tan(fov/2) * (aspect, 1); orthographic: half size
uniform dvec2 cameraShift;       // off-axis lens shift (perspective), voxflow::Camera::shift
uniform int cameraOrthographic;
uniform double cameraNear;
uniform double cameraFar;

struct CameraRay {
  dvec3 origin;
  dvec3 direction;  // unit length, world space
  double tNear;     // distance to the near plane along the ray
  double tFar;      // distance to the far plane along the ray
};

// A perspective ray through ndc of a (possibly sheared) frustum.
CameraRay perspectiveRay(dvec3 eye, dvec3 forward, dvec3 right, dvec3 up, dvec2 halfExtent,
                         dvec2 shift, double near, double far, dvec2 ndc) {
  CameraRay ray;
  dvec3 d = forward + right * (ndc.x * halfExtent.x + shift.x) +
            up * (ndc.y * halfExtent.y + shift.y);
  ray.origin = eye;
  ray.direction = d / length(d);
  double cosAngle = dot(ray.direction, forward);
  ray.tNear = near / cosAngle;
  ray.tFar = far / cosAngle;
  return ray;
}

CameraRay cameraRay(dvec2 ndc) {
  if (cameraOrthographic == 1) {
    CameraRay ray;
    ray.origin = cameraPosition + cameraRight * (ndc.x * cameraHalfExtent.x) +
                 cameraUp * (ndc.y * cameraHalfExtent.y) + cameraForward * cameraNear;
    ray.direction = cameraForward;
    ray.tNear = 0.0;
    ray.tFar = cameraFar - cameraNear;
    return ray;
  }
  return perspectiveRay(cameraPosition, cameraForward, cameraRight, cameraUp, cameraHalfExtent,
                        cameraShift, cameraNear, cameraFar, ndc);
}
